// The grain system's forces: the pair loop over the neighbour list (batched and vectorised),
// then the reduction of the per-thread buffers and the platens. Split from dem_system.cpp;
// compiled with -fno-math-errno -fno-trapping-math (sim/core.cmake) so that the law vectorises.
#include <algorithm>
#include <cmath>
#include <cstdint>

#include "sim/dem_system.hpp"
#include "sim/dem_system_detail.hpp"

namespace tx::sim {

using detail::kHist;
using detail::thread_count;
using detail::thread_id;

// --- forces ---------------------------------------------------------------------------------

namespace {
constexpr int kBatch = 64;  // list entries per batch of the pair loop
/// A batch of list entries of the pair loop in structure-of-arrays form. The loop gathers up
/// to kBatch entries (stage 1), evaluates the contact law on all of them in one vectorised
/// loop (stage 2) and adds forces, torques and dissipation in list order (stage 3): every sum
/// is formed in the order of a one-contact-at-a-time loop, so the results are the same bit
/// for bit (the law's arithmetic is element-wise IEEE either way).
/// Stage 1 leaves out, without a branch, the entries apart whose release is a no-op (no
/// spring: ~40 % of the list here): the law would give them zero force, keep their history
/// and dissipate +0, and adding those zeros to the sums is exact (a sum that starts at +0
/// never becomes -0). A pair apart with a spring goes through the law, which releases it.
struct PairBatch {
  std::int32_t k[kBatch];  ///< list entry of each slot
  // inputs, per entry
  double d[3][kBatch];   ///< x_i - x_j, image applied (m)
  double dist2[kBatch];  ///< |d|^2
  double ri[kBatch], rj[kBatch];
  double dv[3][kBatch];  ///< v_i - v_j
  double wi[3][kBatch], wj[3][kBatch];
  double r_star[kBatch], damping[kBatch];
  double h[contact::kMaxHistory][kBatch];  ///< history in, updated (or released) history out
  // outputs
  double f[3][kBatch];                    ///< force on i (0 apart)
  double ti[3][kBatch], tj[3][kBatch];    ///< l_i (n x F_t), l_j (n x F_t)
  double diss_n[kBatch], diss_t[kBatch];  ///< the law's two dissipation terms (apart: the released spring's, 0)
};

/// Stage 2: the law on entries [0, m) of the batch. Written once, compiled for the baseline
/// ISA and (x86-64) for AVX2 without FMA, picked at run time: same values, 4 lanes instead of 2.
template <class Law>
[[gnu::always_inline]] inline void evaluate_batch_body(const Law& law, PairBatch& b, int m, double dt) {
  // GCC's auto-vectoriser, not `omp simd`: under `omp simd` GCC 12 keeps the law's local
  // arrays as per-lane arrays and gives up; -fno-trapping-math (sim/core.cmake) lets it
  // if-convert the law's selects. A pair apart is evaluated too (its NaNs are dropped).
#pragma GCC ivdep
  for (int c = 0; c < m; ++c) {
    const double ri = b.ri[c], rj = b.rj[c], rs = ri + rj;
    const bool touching = b.dist2[c] < rs * rs;
    const double dist = std::sqrt(b.dist2[c]), inv = 1.0 / dist;
    contact::ContactGeometry g;
    const double n0 = g.n[0] = b.d[0][c] * inv, n1 = g.n[1] = b.d[1][c] * inv, n2 = g.n[2] = b.d[2][c] * inv;
    const double delta = g.overlap = rs - dist;
    const double li = ri - 0.5 * delta, lj = rj - 0.5 * delta;
    // relative velocity at the contact point: v_i - v_j - (l_i w_i + l_j w_j) x n
    const double c0 = li * b.wi[0][c] + lj * b.wj[0][c], c1 = li * b.wi[1][c] + lj * b.wj[1][c],
                 c2 = li * b.wi[2][c] + lj * b.wj[2][c];
    g.v[0] = b.dv[0][c] - (c1 * n2 - c2 * n1);
    g.v[1] = b.dv[1][c] - (c2 * n0 - c0 * n2);
    g.v[2] = b.dv[2][c] - (c0 * n1 - c1 * n0);
    double h[contact::kMaxHistory], released[contact::kMaxHistory];
    for (int q = 0; q < contact::kMaxHistory; ++q) released[q] = h[q] = b.h[q][c];
    double dn = 0, dtan = 0, drel = 0;
    const contact::ContactForce cf = law.force(g, contact::PairConstants{b.r_star[c], b.damping[c]}, h, dt, dn, dtan);
    Law::release(released, drel);  // apart: a spring's energy goes with it
    for (int q = 0; q < contact::kMaxHistory; ++q) b.h[q][c] = touching ? h[q] : released[q];
    const double fn = touching ? cf.normal : 0.0, ft0 = touching ? cf.t[0] : 0.0, ft1 = touching ? cf.t[1] : 0.0,
                 ft2 = touching ? cf.t[2] : 0.0;
    b.f[0][c] = fn * n0 + ft0;
    b.f[1][c] = fn * n1 + ft1;
    b.f[2][c] = fn * n2 + ft2;
    // torques: tau_i = -l_i n x F_t, tau_j = -l_j n x F_t
    const double m0 = n1 * ft2 - n2 * ft1, m1 = n2 * ft0 - n0 * ft2, m2 = n0 * ft1 - n1 * ft0;
    b.ti[0][c] = li * m0;
    b.ti[1][c] = li * m1;
    b.ti[2][c] = li * m2;
    b.tj[0][c] = lj * m0;
    b.tj[1][c] = lj * m1;
    b.tj[2][c] = lj * m2;
    b.diss_n[c] = touching ? dn : drel;
    b.diss_t[c] = touching ? dtan : 0.0;
  }
}
template <class Law>
void evaluate_batch_base(const Law& law, PairBatch& b, int m, double dt) {
  evaluate_batch_body(law, b, m, dt);
}
#if defined(__GNUC__) && defined(__x86_64__)
#define TX_BATCH_AVX2 1
// AVX2 only: FMA (a separate target) would change the rounding
template <class Law>
[[gnu::target("avx2")]] void evaluate_batch_avx2(const Law& law, PairBatch& b, int m, double dt) {
  evaluate_batch_body(law, b, m, dt);
}
#endif
template <class Law>
void evaluate_batch(const Law& law, PairBatch& b, int m, double dt) {
#ifdef TX_BATCH_AVX2
  static const bool avx2 = __builtin_cpu_supports("avx2");
  if (avx2) return evaluate_batch_avx2(law, b, m, dt);
#endif
  evaluate_batch_base(law, b, m, dt);
}
/// What stage 1 of the pair loop reads: the grains' state and the neighbour list.
struct GatherInput {
  const double *x, *v, *w, *r;
  const double* shift;              ///< image code -> (sx Lx, sy Ly, sz Lz)
  const std::int32_t *nb_i, *nb_j;  ///< owner grain i and grain j of each list entry
  const std::int8_t* nb_img;
  const contact::PairConstants* pair_const;
  const double* hist;
};

/// Stage 1: gather list entries from k on into the batch until it holds kBatch or the range
/// ends at ke; returns the next entry and the batch's size m. Each entry is written to slot
/// m, which advances unless the entry is apart with nothing to release (see PairBatch). The
/// owner index per entry (not a cursor over the grains' ranges) keeps the loop branch-free.
template <class Law, bool Periodic>
[[gnu::always_inline]] inline std::int32_t gather_batch(const GatherInput& in, std::int32_t k, std::int32_t ke,
                                                        PairBatch& b, int& m) {
  const double *x = in.x, *v = in.v, *w = in.w, *r = in.r;
  int c = 0;
  for (; k < ke && c < kBatch; ++k) {
    const std::int32_t i = in.nb_i[k], j = in.nb_j[k];
    b.k[c] = k;
    double d0 = x[3 * i] - x[3 * j], d1 = x[3 * i + 1] - x[3 * j + 1], d2 = x[3 * i + 2] - x[3 * j + 2];
    if constexpr (Periodic) {
      const double* sh = &in.shift[3 * in.nb_img[k]];
      d0 -= sh[0];
      d1 -= sh[1];
      d2 -= sh[2];
    }
    b.d[0][c] = d0;
    b.d[1][c] = d1;
    b.d[2][c] = d2;
    const double dist2 = d0 * d0 + d1 * d1 + d2 * d2, ri = r[i], rj = r[j], rs = ri + rj;
    b.dist2[c] = dist2;
    b.ri[c] = ri;
    b.rj[c] = rj;
    for (int q = 0; q < 3; ++q) {
      b.dv[q][c] = v[3 * i + q] - v[3 * j + q];
      b.wi[q][c] = w[3 * i + q];
      b.wj[q][c] = w[3 * j + q];
    }
    b.r_star[c] = in.pair_const[k].r_star;
    b.damping[c] = in.pair_const[k].damping;
    double h[kHist];
    for (int q = 0; q < kHist; ++q) b.h[q][c] = h[q] = in.hist[kHist * k + q];
    c += (dist2 < rs * rs) | Law::release_acts(h);
  }
  m = c;
  return k;
}
}  // namespace

template <class Law, bool Periodic, bool Record>
void DemSystem::pair_forces(const Law& law, double dt, int tid) {
  const Eigen::Index n = position.cols();
  const double* x = position.data();
  const double* v = velocity.data();
  const double* w = angular_velocity.data();
  const double* r = radius.data();
  double shift[81];  // image code -> (sx Lx, sy Ly, sz Lz)
  for (int c = 0; c < 27; ++c) {
    shift[3 * c] = (c % 3 - 1) * box_len_[0];
    shift[3 * c + 1] = ((c / 3) % 3 - 1) * box_len_[1];
    shift[3 * c + 2] = (c / 9 - 1) * box_len_[2];
  }
  {
    const Eigen::Index i0 = split_[tid], i1 = split_[tid + 1];
    // this thread writes grains i >= i0 only (j > i): the buffer below i0 stays unread
    double* F = tid == 0 ? force.data() : tforce_[tid].data();
    double* T = tid == 0 ? torque.data() : ttorque_[tid].data();
    std::fill(F + 3 * i0, F + 3 * n, 0.0);
    std::fill(T + 3 * i0, T + 3 * n, 0.0);
    double diss = 0;
    PairBatch b;
    const GatherInput in{x,           v, w, r, shift, nb_i_.data(), nb_j_.data(), nb_img_.data(), pair_const_.data(),
                         hist_.data()};
    // ic: the grain whose force/torque sums fi, ti are open (added to F, T when its entries end)
    Eigen::Index ic = std::max<Eigen::Index>(i0, 0);
    double fi0 = 0, fi1 = 0, fi2 = 0, ti0 = 0, ti1 = 0, ti2 = 0;
    auto close_grain = [&] {
      F[3 * ic] += fi0;
      F[3 * ic + 1] += fi1;
      F[3 * ic + 2] += fi2;
      T[3 * ic] += ti0;
      T[3 * ic + 1] += ti1;
      T[3 * ic + 2] += ti2;
      fi0 = fi1 = fi2 = ti0 = ti1 = ti2 = 0;
      ++ic;
    };
    const std::int32_t kbeg = ic < i1 ? start_[ic] : 0, kend = ic < i1 ? start_[i1] : 0;
    if constexpr (Record)  // (the entries left out are apart: force 0)
      std::fill(rec_force_.begin() + 3 * kbeg, rec_force_.begin() + 3 * kend, 0.0);
    for (std::int32_t kb = kbeg; kb < kend;) {
      // stage 1: gather the entries that need the law
      int m = 0;
      kb = gather_batch<Law, Periodic>(in, kb, kend, b, m);
      // stage 2: the law, vectorised over the entries
      evaluate_batch(law, b, m, dt);
      // stage 3: sums in list order
      for (int c = 0; c < m; ++c) {
        const std::int32_t k = b.k[c];
        while (ic < nb_i_[k]) close_grain();
        for (int q = 0; q < kHist; ++q) hist_[kHist * k + q] = b.h[q][c];
        diss += b.diss_n[c];
        diss += b.diss_t[c];
        const std::int32_t j = nb_j_[k];
        const double f0 = b.f[0][c], f1 = b.f[1][c], f2 = b.f[2][c];
        fi0 += f0;
        fi1 += f1;
        fi2 += f2;
        F[3 * j] -= f0;
        F[3 * j + 1] -= f1;
        F[3 * j + 2] -= f2;
        ti0 -= b.ti[0][c];
        ti1 -= b.ti[1][c];
        ti2 -= b.ti[2][c];
        T[3 * j] -= b.tj[0][c];
        T[3 * j + 1] -= b.tj[1][c];
        T[3 * j + 2] -= b.tj[2][c];
        if constexpr (Record) {
          const double rs = b.ri[c] + b.rj[c];
          const bool touching = b.dist2[c] < rs * rs;
          touching_[k] = touching ? 1 : 0;
          rec_force_[3 * k] = f0;
          rec_force_[3 * k + 1] = f1;
          rec_force_[3 * k + 2] = f2;
        }
      }
    }
    while (ic < i1) close_grain();
    tdiss_[8 * tid] = diss;
  }
}

void DemSystem::split_list(int nt) {
  // split the grains so each thread gets about the same number of list entries
  const Eigen::Index n = position.cols();
  const std::int64_t total = start_.empty() ? 0 : start_[n];
  split_.assign(static_cast<std::size_t>(nt) + 1, n);
  for (int t = 0; t < nt; ++t) {
    const std::int64_t e0 = total * t / nt;
    split_[t] = std::max<Eigen::Index>(
        std::upper_bound(start_.begin(), start_.end() - 1, static_cast<std::int32_t>(e0)) - start_.begin() - 1, 0);
  }
  split_[0] = 0;
}

void DemSystem::compute_forces(double dt, bool record) {
  const Eigen::Index n = position.cols();
  if (rebuild_needed_ || x_ref_.cols() != n) rebuild();
  const int nt = thread_count(n);
  ensure_buffers(nt);  // (each thread of pair_forces zeroes its own buffers)
  split_list(nt);
  if (record) std::fill(touching_.begin(), touching_.end(), 0);
  const bool platens = (cfg_.bottom_platen || cfg_.top_platen) && !cfg_.periodic;
  PlatenSums ps;
  // One parallel region for the pair loop, the reduction of the thread buffers and the
  // platens (a barrier between them instead of a second fork and join: on a 2-core host with
  // OMP_WAIT_POLICY=passive every wake-up of the other thread costs ~10 us or a time slice).
#pragma omp parallel num_threads(nt)
  {
    const int tid = thread_id();
    // one dispatch on the law per evaluation; its kernel inlines into the loop
    std::visit(
        [&](const auto& law) {
          using Law = std::decay_t<decltype(law)>;
          if (record) {
            if (cfg_.periodic)
              pair_forces<Law, true, true>(law, dt, tid);
            else
              pair_forces<Law, false, true>(law, dt, tid);
          } else {
            if (cfg_.periodic)
              pair_forces<Law, true, false>(law, dt, tid);
            else
              pair_forces<Law, false, false>(law, dt, tid);
          }
        },
        cfg_.grain_grain);
    if (nt > 1 || platens) {
#pragma omp barrier
      std::visit([&](const auto& law) { reduce_and_platen_forces(law, dt, record, nt, ps); }, cfg_.grain_platen);
    }
  }
  if (record && !platens) std::fill(plat_touch_.begin(), plat_touch_.end(), 0);
  bottom_force = Eigen::Vector3d(ps.fb[0], ps.fb[1], ps.fb[2]);
  top_force = Eigen::Vector3d(ps.ft[0], ps.ft[1], ps.ft[2]);
  bottom_stiffness_ = ps.kb;
  top_stiffness_ = ps.kt;
  double diss = 0;
  for (int t = 0; t < nt; ++t) diss += tdiss_[8 * t];
  dissipated_ += diss + ps.diss;
}

template <class Law>
void DemSystem::reduce_and_platen_forces(const Law& law, double dt, bool record, int nt, PlatenSums& ps) {
  // reduce the per-thread buffers, then the platens (each touches only grain i). Called by
  // every thread of compute_forces' region: the loop is shared among them.
  const Eigen::Index n = position.cols();
  const bool bot = cfg_.bottom_platen && !cfg_.periodic, top = cfg_.top_platen && !cfg_.periodic;
  // without platens only the grains a thread >= 1 wrote (i >= split_[1]) have anything to
  // add; below its first grain a buffer holds +0.0, and a force sum is never -0.0 (it starts
  // at +0.0, and x + y rounds an exact zero to +0.0), so skipping those adds changes no bit
  const Eigen::Index ib = bot || top ? 0 : split_[1];
  {
    double lb[3] = {0, 0, 0}, lt[3] = {0, 0, 0}, ld = 0, lkb = 0, lkt = 0;
#pragma omp for schedule(static) nowait
    for (Eigen::Index i = ib; i < n; ++i) {
      for (int t = 1; t < nt; ++t) {
        if (i < split_[t]) continue;
        force.col(i) += tforce_[t].col(i);
        torque.col(i) += ttorque_[t].col(i);
      }
      std::uint8_t touch = 0;
      for (int side = 0; side < 2; ++side) {
        if ((side == 0 && !bot) || (side == 1 && !top)) continue;
        const double nz = side == 0 ? 1.0 : -1.0;
        const double gap = side == 0 ? position(2, i) - bottom_z : top_z - position(2, i);
        const double delta = radius[i] - gap;
        double* ph = &plat_hist_(3 * side, i);  // tangential spring (x, y) and k_t of its last step
        double h[Law::history_size] = {ph[0], ph[1], 0, ph[2]};
        if (delta <= 0) {
          Law::release(h, ld);  // released with the contact
          ph[0] = ph[1] = ph[2] = 0;
          continue;
        }
        touch |= static_cast<std::uint8_t>(1 << side);
        const double li = radius[i] - 0.5 * delta;
        const double vp = side == 0 ? bottom_velocity : top_velocity;
        // v_rel = v_i - v_p - l_i w_i x n, n = (0,0,nz); the plane: R* = R_i, m* = m_i
        contact::ContactGeometry g{{0, 0, nz},
                                   delta,
                                   {velocity(0, i) - li * (angular_velocity(1, i) * nz),
                                    velocity(1, i) + li * (angular_velocity(0, i) * nz), velocity(2, i) - vp}};
        const contact::ContactForce cf = contact::plane_force(law, g, radius[i], mass[i], h, dt, ld);
        (side == 0 ? lkb : lkt) += cf.stiffness;
        ph[0] = h[0], ph[1] = h[1], ph[2] = h[3];  // (no normal component on a plane)
        const double ft0 = cf.t[0], ft1 = cf.t[1];
        const double f[3] = {ft0, ft1, cf.normal * nz};
        for (int d = 0; d < 3; ++d) force(d, i) += f[d];
        // torque -l_i n x F_t
        torque(0, i) -= li * (-nz * ft1);
        torque(1, i) -= li * (nz * ft0);
        double* acc = side == 0 ? lb : lt;
        for (int d = 0; d < 3; ++d) acc[d] -= f[d];
        if (record) {
          Matrix3X& rec = side == 0 ? rec_bottom_ : rec_top_;
          for (int d = 0; d < 3; ++d) rec(d, i) = f[d];
        }
      }
      if (record) plat_touch_[i] = touch;
    }
#pragma omp critical
    {
      for (int d = 0; d < 3; ++d) {
        ps.fb[d] += lb[d];
        ps.ft[d] += lt[d];
      }
      ps.diss += ld;
      ps.kb += lkb;
      ps.kt += lkt;
    }
  }
}

}  // namespace tx::sim
