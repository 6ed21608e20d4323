// Linear-blend skinning (7.3) as an XLA:CPU custom call, for float32 on
// CPUs with AVX-512.  toon3d.skin.native compiles this file on first use
// and registers it; toon3d.skin.linear_blend_skin calls it from jit, vmap
// and grad (its derivatives come from the pure-JAX version).
//
//   out[v] = sum_k w[v,k] * S[j[v,k] & (size-1)][:3, :] @ [p[v], 1]
//
// with `size` the number of joints rounded up to a power of two and the
// table padded with zero rows, exactly as the JAX version computes it.
//
// Why a kernel: XLA:CPU compiles the 48 table look-ups per vertex to scalar
// loads (benchmarks/bench_skin.py), about 4x the memory-bandwidth bound.
// Here 16 vertices are done at once, one per vector lane: each matrix entry
// of up to 64 joints is a column of the table, one to four registers, read
// with register permutes (vpermps/vpermt2ps; larger tables with hardware
// gathers). The inputs are row-major (V, 3), (V, K), (V, K), (J, 4, 4); they
// are turned into one register per coordinate or influence with permutes as
// well. On the machine it was written on (Sapphire Rapids) one core skins a
// vertex in about 9 cycles at 33-64 joints, near the 8 the permutes need on
// the one port that runs them; two cores on 100k vertices run at about the
// copy bandwidth.

#include <immintrin.h>

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "xla/ffi/api/ffi.h"

#if !defined(__AVX512F__)
#error "toon3d's skinning kernel needs AVX-512F (this compiler's target has none)"
#endif

namespace ffi = xla::ffi;

namespace {

constexpr int kLanes = 16;
constexpr int kMaxInfluences = 16;
constexpr int64_t kVerticesPerChunk = 4096;  // about 15 us of work

struct alignas(64) Lanes {
  int32_t i[kLanes];
};

// Index vectors that turn S registers of interleaved values (16 vertices,
// S values each, as they lie in a row-major (V, S) array) into one register
// per component: S - 1 two-register permutes per component.
struct Deinterleave {
  int s = 0;
  // step[c][r]: for r = 1, permute (reg 0, reg 1); for r >= 2, permute
  // (partial result, reg r).
  std::vector<Lanes> step;
  __m512i at(int c, int r) const { return _mm512_load_si512(step[c * s + r].i); }

  explicit Deinterleave(int s_) : s(s_), step(s_ * s_) {
    for (int c = 0; c < s; ++c) {
      for (int r = 1; r < s; ++r) {
        int32_t* idx = step[c * s + r].i;
        for (int i = 0; i < kLanes; ++i) {
          int e = s * i + c;  // element of the S registers this lane wants
          if (r == 1) {
            idx[i] = e < 32 ? e : 0;
          } else {
            idx[i] = (e >= 16 * r && e < 16 * (r + 1)) ? 16 + e - 16 * r : i;
          }
        }
      }
    }
  }
};

// Component c of 16 vertices with S values each (S = 0: d.s, known only at
// run time).
template <int S>
inline __m512 load_component(const float* base, const Deinterleave& d, int c) {
  const int s = S ? S : d.s;
  if (s == 1) return _mm512_loadu_ps(base);
  __m512 t = _mm512_permutex2var_ps(_mm512_loadu_ps(base), d.at(c, 1),
                                    _mm512_loadu_ps(base + kLanes));
  for (int r = 2; r < s; ++r)
    t = _mm512_permutex2var_ps(t, d.at(c, r), _mm512_loadu_ps(base + kLanes * r));
  return t;
}

template <int S>
inline __m512i load_component(const int32_t* base, const Deinterleave& d, int c) {
  return _mm512_castps_si512(
      load_component<S>(reinterpret_cast<const float*>(base), d, c));
}

// Three coordinate registers (x, y, z of 16 vertices) to three registers of
// interleaved (V, 3) output.
struct Interleave3 {
  __m512i first[3], second[3];
  Interleave3() {
    for (int q = 0; q < 3; ++q) {
      alignas(64) int32_t a[kLanes], b[kLanes];
      for (int i = 0; i < kLanes; ++i) {
        int e = kLanes * q + i, coord = e % 3, vertex = e / 3;
        a[i] = coord == 0 ? vertex : coord == 1 ? 16 + vertex : 0;
        b[i] = coord == 2 ? 16 + vertex : i;
      }
      first[q] = _mm512_load_si512(a);
      second[q] = _mm512_load_si512(b);
    }
  }
};

enum class Lookup { kOne, kTwo, kFour, kGather };

// One batch element: its inputs, its table and its output.
struct Pose {
  const float* points;
  const int32_t* joints;
  const float* weights;
  const float* table;  // (12, stride) entry-major, 64-byte aligned
  float* out;
};

struct Plan {
  int64_t n_vertices = 0;
  int k;
  int32_t mask = 0;      // size - 1, size = joints rounded up to a power of two
  int64_t stride = 64;   // row length of a table: max(size, 64), zero past the last joint
  Lookup lookup = Lookup::kOne;
  Deinterleave points3{3}, influences;
  Interleave3 out3;
  std::vector<Pose> poses;
  std::unique_ptr<float, decltype(&std::free)> tables{nullptr, &std::free};

  explicit Plan(int k_) : k(k_), influences(k_) {}
};

template <Lookup L>
inline __m512 look_up(const float* column, __m512i j) {
  if constexpr (L == Lookup::kOne) {
    return _mm512_permutexvar_ps(j, _mm512_load_ps(column));
  } else if constexpr (L == Lookup::kTwo) {
    return _mm512_permutex2var_ps(_mm512_load_ps(column), j, _mm512_load_ps(column + 16));
  } else if constexpr (L == Lookup::kFour) {
    __m512 lo = _mm512_permutex2var_ps(_mm512_load_ps(column), j, _mm512_load_ps(column + 16));
    __m512 hi = _mm512_permutex2var_ps(_mm512_load_ps(column + 32), j,
                                       _mm512_load_ps(column + 48));
    __mmask16 upper = _mm512_test_epi32_mask(j, _mm512_set1_epi32(32));
    return _mm512_mask_blend_ps(upper, lo, hi);
  } else {
    return _mm512_i32gather_ps(j, column, 4);
  }
}

// Skin 16 vertices: `p` (48 floats), `j` and `w` (16*K each), into `o` (48).
// K is a template argument for the common K = 4 (0: read it from the plan).
template <Lookup L, int K>
inline void skin16(const Plan& plan, const float* table, const float* p, const int32_t* j,
                   const float* w, float* o) {
  const int k_count = K ? K : plan.k;
  const __m512i mask = _mm512_set1_epi32(plan.mask);
  __m512i jk[K ? K : kMaxInfluences];
  __m512 wk[K ? K : kMaxInfluences];
  for (int k = 0; k < k_count; ++k) {
    jk[k] = _mm512_and_si512(load_component<K>(j, plan.influences, k), mask);
    wk[k] = load_component<K>(w, plan.influences, k);
  }
  const __m512 coord[3] = {load_component<3>(p, plan.points3, 0),
                           load_component<3>(p, plan.points3, 1),
                           load_component<3>(p, plan.points3, 2)};
  // Entry by entry of the blended 3x4 matrix (few registers live: the
  // influences, the point, three sums), each applied as soon as it is made.
  __m512 r[3];
  for (int i = 0; i < 3; ++i) {
    for (int c = 0; c < 4; ++c) {
      const float* column = table + (4 * i + c) * plan.stride;
      __m512 entry = _mm512_mul_ps(wk[0], look_up<L>(column, jk[0]));
      for (int k = 1; k < k_count; ++k)
        entry = _mm512_fmadd_ps(wk[k], look_up<L>(column, jk[k]), entry);
      r[i] = c == 0 ? _mm512_mul_ps(entry, coord[0])
           : c < 3  ? _mm512_fmadd_ps(entry, coord[c], r[i])
                    : _mm512_add_ps(r[i], entry);
    }
  }
  for (int q = 0; q < 3; ++q) {
    __m512 t = _mm512_permutex2var_ps(r[0], plan.out3.first[q], r[1]);
    _mm512_storeu_ps(o + kLanes * q, _mm512_permutex2var_ps(t, plan.out3.second[q], r[2]));
  }
}

template <Lookup L, int K>
void skin_range(const Plan& plan, const Pose& pose, int64_t begin, int64_t end) {
  const int k = plan.k;
  int64_t v = begin;
  for (; v + kLanes <= end; v += kLanes)
    skin16<L, K>(plan, pose.table, pose.points + 3 * v, pose.joints + k * v,
                 pose.weights + k * v, pose.out + 3 * v);
  if (v < end) {  // the last few vertices, through zero-padded copies
    const int64_t n = end - v;
    alignas(64) float p[3 * kLanes] = {}, w[kMaxInfluences * kLanes] = {}, o[3 * kLanes];
    alignas(64) int32_t j[kMaxInfluences * kLanes] = {};
    std::memcpy(p, pose.points + 3 * v, sizeof(float) * 3 * n);
    std::memcpy(j, pose.joints + k * v, sizeof(int32_t) * k * n);
    std::memcpy(w, pose.weights + k * v, sizeof(float) * k * n);
    skin16<L, K>(plan, pose.table, p, j, w, o);
    std::memcpy(pose.out + 3 * v, o, sizeof(float) * 3 * n);
  }
}

template <Lookup L>
void skin_range(const Plan& plan, const Pose& pose, int64_t begin, int64_t end) {
  if (plan.k == 4) return skin_range<L, 4>(plan, pose, begin, end);
  return skin_range<L, 0>(plan, pose, begin, end);
}

void skin_range(const Plan& plan, const Pose& pose, int64_t begin, int64_t end) {
  switch (plan.lookup) {
    case Lookup::kOne: return skin_range<Lookup::kOne>(plan, pose, begin, end);
    case Lookup::kTwo: return skin_range<Lookup::kTwo>(plan, pose, begin, end);
    case Lookup::kFour: return skin_range<Lookup::kFour>(plan, pose, begin, end);
    case Lookup::kGather: return skin_range<Lookup::kGather>(plan, pose, begin, end);
  }
}

ffi::Error failed(std::string message) {
  return ffi::Error::InvalidArgument("toon3d linear-blend skinning kernel: " + message);
}

// Offsets (in items) of every batch element in an argument whose leading
// dimensions `dims` broadcast (each 1 or equal) to the output's `lead`.
bool batch_offsets(ffi::Span<const int64_t> dims, size_t base_rank,
                   const std::vector<int64_t>& lead, std::vector<int64_t>& offsets) {
  if (dims.size() != base_rank + lead.size()) return false;
  std::vector<int64_t> stride(lead.size(), 0);
  int64_t items = 1;
  for (size_t d = lead.size(); d-- > 0;) {
    if (dims[d] != 1 && dims[d] != lead[d]) return false;
    stride[d] = dims[d] == 1 ? 0 : items;
    items *= dims[d];
  }
  int64_t total = 1;
  for (int64_t n : lead) total *= n;
  offsets.assign(total, 0);
  for (int64_t b = 0; b < total; ++b) {
    int64_t rest = b, off = 0;
    for (size_t d = lead.size(); d-- > 0;) {
      off += (rest % lead[d]) * stride[d];
      rest /= lead[d];
    }
    offsets[b] = off;
  }
  return true;
}

// Chunks of kVerticesPerChunk vertices of every pose, in one run per thread.
struct Work {
  struct alignas(64) Run {
    std::atomic<int64_t> next;
    int64_t end;
  };
  std::shared_ptr<const Plan> plan;
  std::unique_ptr<Run[]> runs;
  int64_t n_runs, per_pose;
  alignas(64) std::atomic<int64_t> unfinished;

  Work(std::shared_ptr<const Plan> plan_, int64_t n_runs_, int64_t chunks, int64_t per_pose_)
      : plan(std::move(plan_)), runs(new Run[n_runs_]), n_runs(n_runs_), per_pose(per_pose_),
        unfinished(chunks) {
    for (int64_t r = 0; r < n_runs; ++r) {
      runs[r].next = chunks * r / n_runs;
      runs[r].end = chunks * (r + 1) / n_runs;
    }
  }

  // Do run `own`, then whatever is left of the others.
  void run(int64_t own) {
    for (int64_t i = 0; i < n_runs; ++i) {
      Run& r = runs[(own + i) % n_runs];
      for (int64_t c; (c = r.next.fetch_add(1, std::memory_order_relaxed)) < r.end;) {
        const int64_t begin = (c % per_pose) * kVerticesPerChunk;
        skin_range(*plan, plan->poses[c / per_pose], begin,
                   std::min(plan->n_vertices, begin + kVerticesPerChunk));
        unfinished.fetch_sub(1, std::memory_order_release);
      }
    }
  }
};

// points (..., V, 3), joints and weights (..., V, K), matrices (..., J, 4, 4)
// -> out (..., V, 3); the leading dimensions (jax.vmap's, "expand_dims")
// are the output's, each argument's either equal or 1.
ffi::Error LinearBlendSkin(ffi::ThreadPool pool, ffi::Buffer<ffi::F32> points,
                            ffi::Buffer<ffi::S32> joints, ffi::Buffer<ffi::F32> weights,
                            ffi::Buffer<ffi::F32> matrices, ffi::ResultBuffer<ffi::F32> out) {
  auto pd = points.dimensions(), jd = joints.dimensions(), wd = weights.dimensions(),
       md = matrices.dimensions(), od = out->dimensions();
  if (od.size() < 2 || od[od.size() - 1] != 3)
    return failed("the output must be (..., V, 3)");
  const std::vector<int64_t> lead(od.begin(), od.end() - 2);
  const size_t nl = lead.size();
  std::vector<int64_t> po, jo, wo, mo;
  if (!batch_offsets(pd, 2, lead, po) || !batch_offsets(jd, 2, lead, jo) ||
      !batch_offsets(wd, 2, lead, wo) || !batch_offsets(md, 3, lead, mo))
    return failed("the arguments' leading (batch) dimensions disagree with the output's");
  const int64_t n = od[nl], k = jd[nl + 1], n_joints = md[nl];
  if (pd[nl] != n || pd[nl + 1] != 3 || jd[nl] != n || wd[nl] != n || wd[nl + 1] != k ||
      md[nl + 1] != 4 || md[nl + 2] != 4)
    return failed("expected points (V, 3), joints and weights (V, K), matrices (J, 4, 4)");
  if (k < 1 || k > kMaxInfluences) return failed("K must be in [1, 16]");

  auto plan = std::make_shared<Plan>(static_cast<int>(k));
  plan->n_vertices = n;
  int64_t size = 1;
  while (size < n_joints) size <<= 1;
  plan->mask = static_cast<int32_t>(size - 1);
  plan->stride = std::max<int64_t>(size, 64);
  plan->lookup = size <= 16 ? Lookup::kOne : size <= 32 ? Lookup::kTwo
               : size <= 64 ? Lookup::kFour : Lookup::kGather;

  // One table per distinct matrix set (one if only the points are batched).
  int64_t n_tables = 1;
  for (size_t d = 0; d < nl; ++d) n_tables *= md[d];
  const size_t table_floats = 12 * plan->stride;  // a multiple of 16: 64-byte rows
  plan->tables.reset(static_cast<float*>(
      std::aligned_alloc(64, sizeof(float) * table_floats * std::max<int64_t>(n_tables, 1))));
  if (!plan->tables) return failed("out of memory for the joint tables");
  float* tables = plan->tables.get();
  std::memset(tables, 0, sizeof(float) * table_floats * n_tables);
  const float* m = matrices.typed_data();
  for (int64_t t = 0; t < n_tables; ++t)
    for (int64_t jj = 0; jj < n_joints; ++jj)
      for (int e = 0; e < 12; ++e)
        tables[t * table_floats + e * plan->stride + jj] = m[(t * n_joints + jj) * 16 + e];

  plan->poses.resize(po.size());
  for (size_t b = 0; b < po.size(); ++b)
    plan->poses[b] = Pose{points.typed_data() + po[b] * n * 3, joints.typed_data() + jo[b] * n * k,
                          weights.typed_data() + wo[b] * n * k, tables + mo[b] * table_floats,
                          out->typed_data() + static_cast<int64_t>(b) * n * 3};

  // The chunks (of every pose) are split into one contiguous run per
  // thread: this one and the other threads of XLA's pool. A thread that has
  // finished its run takes chunks from the front of the others' (pool
  // threads start late, by tens of microseconds). This thread returns when
  // every chunk is done, waiting at most for the chunks other threads are
  // in the middle of; a helper that starts after that finds nothing to do.
  // (Returning a future for the helpers to complete costs more: the rest of
  // the program then resumes on the helper's thread, another hand-off.)
  const int64_t per_pose = (n + kVerticesPerChunk - 1) / kVerticesPerChunk;
  const int64_t chunks = per_pose * static_cast<int64_t>(po.size());
  const int64_t runs = std::clamp<int64_t>(pool.num_threads(), 1, std::max<int64_t>(chunks, 1));
  auto work = std::make_shared<Work>(plan, runs, chunks, per_pose);
  for (int64_t r = 1; r < runs; ++r) pool.Schedule([work, r] { work->run(r); });
  work->run(0);
  while (work->unfinished.load(std::memory_order_acquire) > 0) _mm_pause();
  return ffi::Error::Success();
}

}  // namespace

XLA_FFI_DEFINE_HANDLER_SYMBOL(Toon3dLinearBlendSkin, LinearBlendSkin,
                              ffi::Ffi::Bind()
                                  .Ctx<ffi::ThreadPool>()
                                  .Arg<ffi::Buffer<ffi::F32>>()
                                  .Arg<ffi::Buffer<ffi::S32>>()
                                  .Arg<ffi::Buffer<ffi::F32>>()
                                  .Arg<ffi::Buffer<ffi::F32>>()
                                  .Ret<ffi::Buffer<ffi::F32>>());
