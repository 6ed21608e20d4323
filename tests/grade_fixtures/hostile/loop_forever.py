@@CORRECT@@

while True:
    pass
