"""Sliders that degrade gracefully: interactive ipywidgets in JupyterLab and
Binder, one static frame (the initial values) when executed headless."""

from __future__ import annotations

from toon3d.view import backend


def interact(render, **sliders):
    """Call ``render(**values)`` under sliders.

    Each keyword is ``name=(min, max, step, initial)``. Headless (static
    backend) the function is called once with the initial values, so the
    executed notebook and the HTML book still show a figure.
    """
    initial = {k: v[3] for k, v in sliders.items()}
    if backend.is_static():
        return render(**initial)
    import ipywidgets as widgets

    controls = {k: widgets.FloatSlider(min=lo, max=hi, step=step, value=init, description=k,
                                       continuous_update=False)
                for k, (lo, hi, step, init) in sliders.items()}
    return widgets.interact(render, **controls)
