#include "sim/dem_system.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "core/error.hpp"

#ifdef _OPENMP
#include <omp.h>
#endif

namespace tx::sim {

namespace {
// Below this many grains the OpenMP barriers cost more than the work: run serially.
constexpr Eigen::Index kParallelMin = 1000;
int thread_count(Eigen::Index n) {
#ifdef _OPENMP
  return n >= kParallelMin ? omp_get_max_threads() : 1;
#else
  (void)n;
  return 1;
#endif
}
int thread_id() {
#ifdef _OPENMP
  return omp_get_thread_num();
#else
  return 0;
#endif
}
inline int image_code(int sx, int sy, int sz) { return (sx + 1) + 3 * (sy + 1) + 9 * (sz + 1); }
// history doubles per list entry (the largest law's)
constexpr int kHist = contact::kMaxHistory;
}  // namespace

void DemSystem::set_config(const Config& c) {
  cfg_ = c;
  if (cfg_.periodic)
    for (int d = 0; d < 3; ++d) box_len_[d] = cfg_.box_hi[d] - cfg_.box_lo[d];
  rebuild_needed_ = true;
}

void DemSystem::set_grains(const Matrix3X& pos, const Eigen::VectorXd& rad, const Eigen::VectorXd& m) {
  const Eigen::Index n = pos.cols();
  position = pos;
  radius = rad;
  mass = m;
  velocity = Matrix3X::Zero(3, n);
  angular_velocity = Matrix3X::Zero(3, n);
  force = Matrix3X::Zero(3, n);
  torque = Matrix3X::Zero(3, n);
  inv_mass_ = mass.cwiseInverse();
  inv_inertia_.resize(n);
  for (Eigen::Index i = 0; i < n; ++i) inv_inertia_[i] = 1.0 / (0.4 * mass[i] * radius[i] * radius[i]);
  plat_hist_ = Eigen::Matrix<double, 6, Eigen::Dynamic>::Zero(6, n);
  rec_bottom_ = Matrix3X::Zero(3, n);
  rec_top_ = Matrix3X::Zero(3, n);
  plat_touch_.assign(static_cast<std::size_t>(n), 0);
  start_.assign(static_cast<std::size_t>(n) + 1, 0);
  nb_j_.clear();
  nb_img_.clear();
  hist_.clear();
  rebuild_needed_ = true;
}

void DemSystem::set_masses(const Eigen::VectorXd& m) {
  mass = m;
  inv_mass_ = mass.cwiseInverse();
  for (Eigen::Index i = 0; i < mass.size(); ++i) inv_inertia_[i] = 1.0 / (0.4 * mass[i] * radius[i] * radius[i]);
  if (nb_j_.size()) update_pair_constants(start_, nb_j_);
}

void DemSystem::ensure_buffers(int threads) {
  const Eigen::Index n = position.cols();
  if (static_cast<int>(tforce_.size()) != threads || (threads > 0 && tforce_[0].cols() != n)) {
    tforce_.assign(static_cast<std::size_t>(threads), Matrix3X::Zero(3, n));
    ttorque_.assign(static_cast<std::size_t>(threads), Matrix3X::Zero(3, n));
  }
  tdiss_.resize(static_cast<std::size_t>(threads) * 8);  // padded against false sharing
  std::fill(tdiss_.begin(), tdiss_.end(), 0.0);
}

namespace {
/// One component of a half kick (hm = dt / 2m, hi = dt / 2I) with Cundall local damping
/// F (1 - alpha sgn(F v)). Returns the energy the damping took: its force against the mean
/// velocity of the kick, exactly its share of the kick's change of kinetic energy.
inline double half_kick(double& v, double& w, double f, double t, double hm, double hi, double alpha, double dt) {
  if (!(alpha > 0)) {
    v += hm * f;
    w += hi * t;
    return 0;
  }
  const double pf = f * v, pt = t * w;
  const double fd = alpha * (pf > 0 ? f : (pf < 0 ? -f : 0)), td = alpha * (pt > 0 ? t : (pt < 0 ? -t : 0));
  const double v0 = v, w0 = w;
  v += hm * (f - fd);
  w += hi * (t - td);
  return (fd * (v0 + v) + td * (w0 + w)) * 0.25 * dt;
}
}  // namespace

void DemSystem::kick_drift(double dt) {
  const Eigen::Index n = position.cols();
  const double alpha = cfg_.local_damping;
  double* v = velocity.data();
  double* x = position.data();
  double* w = angular_velocity.data();
  const double* f = force.data();
  const double* t = torque.data();
  const double* xr = x_ref_.cols() == n ? x_ref_.data() : nullptr;
  double disp2 = 0, vmax2 = 0, diss = 0;
  std::int64_t imax = -1;
  bool bad = false;
  std::int64_t ibad = -1;
#pragma omp parallel if (n >= kParallelMin)
  {
    double ldisp2 = 0, lvmax2 = 0, ldiss = 0;
    std::int64_t limax = -1, lbad = -1;
#pragma omp for schedule(static) nowait
    for (Eigen::Index i = 0; i < n; ++i) {
      const double hm = 0.5 * dt * inv_mass_[i], hi = 0.5 * dt * inv_inertia_[i];
      double v2 = 0, d2 = 0;
      for (int k = 0; k < 3; ++k) {
        ldiss += half_kick(v[3 * i + k], w[3 * i + k], f[3 * i + k], t[3 * i + k], hm, hi, alpha, dt);
        x[3 * i + k] += dt * v[3 * i + k];
        v2 += v[3 * i + k] * v[3 * i + k];
        if (xr) {
          const double d = x[3 * i + k] - xr[3 * i + k];
          d2 += d * d;
        }
      }
      if (!(v2 <= std::numeric_limits<double>::max()) || !std::isfinite(x[3 * i] + x[3 * i + 1] + x[3 * i + 2])) {
        if (lbad < 0) lbad = i;
      }
      if (v2 > lvmax2) {
        lvmax2 = v2;
        limax = i;
      }
      ldisp2 = std::max(ldisp2, d2);
    }
#pragma omp critical
    {
      disp2 = std::max(disp2, ldisp2);
      if (lvmax2 > vmax2 || (lvmax2 == vmax2 && limax >= 0 && (imax < 0 || limax < imax))) {
        vmax2 = lvmax2;
        imax = limax;
      }
      diss += ldiss;  // two terms for two threads: order-independent
      if (lbad >= 0 && (!bad || lbad < ibad)) {
        bad = true;
        ibad = lbad;
      }
    }
  }
  dissipated_ += diss;
  if (bad) {
    max_speed_ = std::numeric_limits<double>::quiet_NaN();
    max_speed_index_ = ibad;
  } else {
    max_speed_ = std::sqrt(vmax2);
    max_speed_index_ = imax;
  }
  if (!xr || 4 * disp2 > cfg_.skin * cfg_.skin) rebuild_needed_ = true;
}

void DemSystem::kick(double dt) {
  const Eigen::Index n = position.cols();
  const double alpha = cfg_.local_damping;
  double* v = velocity.data();
  double* w = angular_velocity.data();
  const double* f = force.data();
  const double* t = torque.data();
  double diss = 0;
#pragma omp parallel for schedule(static) reduction(+ : diss) if (n >= kParallelMin)
  for (Eigen::Index i = 0; i < n; ++i) {
    const double hm = 0.5 * dt * inv_mass_[i], hi = 0.5 * dt * inv_inertia_[i];
    for (int k = 0; k < 3; ++k) {
      diss += half_kick(v[3 * i + k], w[3 * i + k], f[3 * i + k], t[3 * i + k], hm, hi, alpha, dt);
    }
  }
  dissipated_ += diss;
}

void DemSystem::move_platens(double dt) {
  bottom_z += bottom_velocity * dt;
  top_z += top_velocity * dt;
}

void DemSystem::set_box_height(double lz) {
  if (!cfg_.periodic) throw InternalError("set_box_height on a non-periodic system");
  const double lo = cfg_.box_lo[2], f = lz / box_len_[2];
  for (Eigen::Index i = 0; i < position.cols(); ++i) {
    position(2, i) = lo + (position(2, i) - lo) * f;
    if (x_ref_.cols() == position.cols()) x_ref_(2, i) = lo + (x_ref_(2, i) - lo) * f;
  }
  box_len_[2] = lz;
  cfg_.box_hi[2] = lo + lz;
}

// --- neighbour list ---------------------------------------------------------------------

void DemSystem::update_pair_constants(const std::vector<std::int32_t>& start, const std::vector<std::int32_t>& nbj) {
  const Eigen::Index n = position.cols();
  pair_const_.resize(nbj.size());
  std::visit(
      [&](const auto& law) {
        for (Eigen::Index i = 0; i < n; ++i)
          for (std::int32_t k = start[i]; k < start[i + 1]; ++k) {
            const std::int32_t j = nbj[k];
            pair_const_[k] = law.pair_constants(radius[i] * radius[j] / (radius[i] + radius[j]),
                                                mass[i] * mass[j] / (mass[i] + mass[j]));
          }
      },
      cfg_.grain_grain);
}

/// Cells of the neighbour search: grains binned by position (CSR), cells at least the cut-off wide.
struct DemSystem::CellList {
  int nc[3];
  std::vector<int> cell_of;
  std::vector<std::int32_t> cstart, clist;
};

DemSystem::CellList DemSystem::cell_list() {
  const Eigen::Index n = position.cols();
  CellList cl;
  int* nc = cl.nc;
  const double rmax = n ? radius.maxCoeff() : 0;
  const double cut = 2 * rmax + cfg_.skin;
  Eigen::Vector3d lo, hi;
  if (cfg_.periodic) {
    lo = cfg_.box_lo;
    hi = cfg_.box_hi;
    // wrap into the box (the list stores images, so positions may leave it between builds)
    for (Eigen::Index i = 0; i < n; ++i)
      for (int d = 0; d < 3; ++d) {
        double& xd = position(d, i);
        xd -= box_len_[d] * std::floor((xd - lo[d]) / box_len_[d]);
      }
  } else {
    lo = n ? Eigen::Vector3d(position.rowwise().minCoeff()) : Eigen::Vector3d::Zero();
    hi = n ? Eigen::Vector3d(position.rowwise().maxCoeff()) : Eigen::Vector3d::Zero();
  }
  double csz[3];
  for (int d = 0; d < 3; ++d) {
    const double len = std::max(hi[d] - lo[d], 1e-300);
    nc[d] = std::max(1, static_cast<int>(std::floor(len / cut)));
    if (!cfg_.periodic) nc[d] = std::min(nc[d], 1 << 10);
    if (cfg_.periodic && nc[d] < 3) throw InputError("", "periodic box smaller than three neighbour cells");
    csz[d] = len / nc[d];
  }
  const std::size_t ncell = static_cast<std::size_t>(nc[0]) * nc[1] * nc[2];
  std::vector<int>& cell_of = cl.cell_of;
  std::vector<std::int32_t>& cstart = cl.cstart;
  std::vector<std::int32_t>& clist = cl.clist;
  cell_of.resize(static_cast<std::size_t>(n));
  cstart.assign(ncell + 1, 0);
  clist.resize(static_cast<std::size_t>(n));
  for (Eigen::Index i = 0; i < n; ++i) {
    int c[3];
    for (int d = 0; d < 3; ++d) c[d] = std::clamp(static_cast<int>((position(d, i) - lo[d]) / csz[d]), 0, nc[d] - 1);
    cell_of[i] = c[0] + nc[0] * (c[1] + nc[1] * c[2]);
    ++cstart[cell_of[i] + 1];
  }
  for (std::size_t c = 0; c < ncell; ++c) cstart[c + 1] += cstart[c];
  {
    std::vector<std::int32_t> fill(cstart.begin(), cstart.end() - 1);
    for (Eigen::Index i = 0; i < n; ++i) clist[fill[cell_of[i]]++] = static_cast<std::int32_t>(i);
  }
  return cl;
}

std::vector<std::vector<std::int64_t>> DemSystem::candidate_pairs(const CellList& cl) const {
  const Eigen::Index n = position.cols();
  const int* nc = cl.nc;
  const std::vector<int>& cell_of = cl.cell_of;
  const std::vector<std::int32_t>& cstart = cl.cstart;
  const std::vector<std::int32_t>& clist = cl.clist;
  // candidate lists per grain, built in parallel into per-thread chunks, then concatenated
  std::vector<std::vector<std::int64_t>> per_i(static_cast<std::size_t>(n));  // j | img << 32
#pragma omp parallel for schedule(dynamic, 64) if (n >= kParallelMin)
  for (Eigen::Index i = 0; i < n; ++i) {
    const int ci = cell_of[i];
    const int cx = ci % nc[0], cy = (ci / nc[0]) % nc[1], cz = ci / (nc[0] * nc[1]);
    std::vector<std::int64_t>& out = per_i[i];
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          int c[3] = {cx + dx, cy + dy, cz + dz}, s[3] = {0, 0, 0};
          bool skip = false;
          for (int d = 0; d < 3; ++d) {
            if (c[d] < 0 || c[d] >= nc[d]) {
              if (!cfg_.periodic) {
                skip = true;
                break;
              }
              s[d] = c[d] < 0 ? -1 : 1;  // neighbour cell is an image across the boundary
              c[d] -= s[d] * nc[d];
            }
          }
          if (skip) continue;
          const int cc = c[0] + nc[0] * (c[1] + nc[1] * c[2]);
          for (std::int32_t q = cstart[cc]; q < cstart[cc + 1]; ++q) {
            const std::int32_t j = clist[q];
            if (j <= i) continue;
            double r2 = 0;
            for (int d = 0; d < 3; ++d) {
              const double dd = position(d, i) - position(d, j) - s[d] * box_len_[d];
              r2 += dd * dd;
            }
            const double rc = radius[i] + radius[j] + cfg_.skin;
            if (r2 < rc * rc)
              out.push_back(static_cast<std::int64_t>(j) |
                            (static_cast<std::int64_t>(image_code(s[0], s[1], s[2])) << 32));
          }
        }
    std::sort(out.begin(), out.end());
  }
  return per_i;
}

void DemSystem::rebuild() {
  const Eigen::Index n = position.cols();
  ++rebuilds_;
  const std::vector<std::vector<std::int64_t>> per_i = candidate_pairs(cell_list());
  std::vector<std::int32_t> new_start(static_cast<std::size_t>(n) + 1, 0);
  for (Eigen::Index i = 0; i < n; ++i) new_start[i + 1] = new_start[i] + static_cast<std::int32_t>(per_i[i].size());
  const std::size_t m = static_cast<std::size_t>(new_start[n]);
  std::vector<std::int32_t> new_j(m);
  std::vector<std::int8_t> new_img(m);
  std::vector<double> new_hist(kHist * m, 0.0);
  // carry the tangential springs over by a sorted merge of old and new entries of each grain
#pragma omp parallel for schedule(static) if (n >= kParallelMin)
  for (Eigen::Index i = 0; i < n; ++i) {
    std::int32_t k = new_start[i];
    std::int32_t o = start_.size() == static_cast<std::size_t>(n) + 1 ? start_[i] : 0;
    const std::int32_t oe = start_.size() == static_cast<std::size_t>(n) + 1 ? start_[i + 1] : 0;
    for (std::int64_t key : per_i[i]) {
      const std::int32_t j = static_cast<std::int32_t>(key & 0xffffffff);
      const std::int8_t img = static_cast<std::int8_t>(key >> 32);
      new_j[k] = j;
      new_img[k] = img;
      while (o < oe && (nb_j_[o] < j || (nb_j_[o] == j && nb_img_[o] < img))) ++o;
      if (o < oe && nb_j_[o] == j && nb_img_[o] == img)
        for (int d = 0; d < kHist; ++d) new_hist[kHist * k + d] = hist_[kHist * o + d];
      ++k;
    }
  }
  update_pair_constants(new_start, new_j);
  start_.swap(new_start);
  nb_j_.swap(new_j);
  nb_img_.swap(new_img);
  hist_.swap(new_hist);
  rec_force_.assign(3 * m, 0.0);
  touching_.assign(m, 0);
  x_ref_ = position;
  rebuild_needed_ = false;
}

std::vector<std::int64_t> DemSystem::spatial_sort() {
  const Eigen::Index n = position.cols();
  std::vector<std::int64_t> perm(static_cast<std::size_t>(n));
  std::iota(perm.begin(), perm.end(), 0);
  if (n == 0) return perm;
  const Eigen::Vector3d lo = position.rowwise().minCoeff();
  const double cell = 2 * radius.maxCoeff();
  auto key = [&](std::int64_t i) {
    std::uint64_t k = 0;
    std::uint32_t c[3];
    for (int d = 0; d < 3; ++d) c[d] = static_cast<std::uint32_t>((position(d, i) - lo[d]) / cell) & 0x1fffff;
    for (int b = 20; b >= 0; --b)  // Morton order (z-curve)
      for (int d = 2; d >= 0; --d) k = (k << 1) | ((c[d] >> b) & 1u);
    return k;
  };
  std::vector<std::uint64_t> keys(static_cast<std::size_t>(n));
  for (Eigen::Index i = 0; i < n; ++i) keys[i] = key(i);
  std::stable_sort(perm.begin(), perm.end(), [&](std::int64_t a, std::int64_t b) { return keys[a] < keys[b]; });
  auto permute3 = [&](Matrix3X& mtx) {
    Matrix3X o(3, n);
    for (Eigen::Index k = 0; k < n; ++k) o.col(k) = mtx.col(perm[k]);
    mtx.swap(o);
  };
  auto permute1 = [&](Eigen::VectorXd& v) {
    Eigen::VectorXd o(n);
    for (Eigen::Index k = 0; k < n; ++k) o[k] = v[perm[k]];
    v.swap(o);
  };
  permute3(position);
  permute3(velocity);
  permute3(angular_velocity);
  permute3(force);
  permute3(torque);
  permute1(radius);
  permute1(mass);
  permute1(inv_mass_);
  permute1(inv_inertia_);
  Eigen::Matrix<double, 6, Eigen::Dynamic> ph(6, n);
  for (Eigen::Index k = 0; k < n; ++k) ph.col(k) = plat_hist_.col(perm[k]);
  plat_hist_.swap(ph);
  // pair history is dropped: sort before the first step (or accept fresh springs)
  start_.assign(static_cast<std::size_t>(n) + 1, 0);
  nb_j_.clear();
  nb_img_.clear();
  hist_.clear();
  rebuild_needed_ = true;
  return perm;
}

// --- forces ---------------------------------------------------------------------------------

namespace {
constexpr int kBatch = 64;  // list entries per batch of the pair loop
/// A batch of list entries of the pair loop in structure-of-arrays form. The loop gathers
/// kBatch entries (stage 1), evaluates the contact law on all of them in one vectorised loop
/// (stage 2; the pairs apart get zero force and their spring released, by selects: most
/// entries touch, ~60 % here, and a branch on it is mispredicted a third of the time) and adds
/// forces, torques and dissipation in list order (stage 3): every sum is formed in the order
/// of a one-contact-at-a-time loop, so the results are the same bit for bit (the law's
/// arithmetic is element-wise IEEE either way, and adding the zeros of a pair apart is exact).
struct PairBatch {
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
}  // namespace

template <class Law, bool Periodic, bool Record>
void DemSystem::pair_forces(const Law& law, double dt) {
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
  const int nt = static_cast<int>(tforce_.size());
  // split the grains so each thread gets about the same number of list entries
  const std::int64_t total = start_.empty() ? 0 : start_[n];
#pragma omp parallel num_threads(nt)
  {
    const int tid = thread_id();
    const int nth = nt;
    const std::int64_t e0 = total * tid / nth, e1 = total * (tid + 1) / nth;
    const Eigen::Index i0 =
        std::upper_bound(start_.begin(), start_.end() - 1, static_cast<std::int32_t>(e0)) - start_.begin() - 1;
    const Eigen::Index i1 =
        tid == nth - 1
            ? n
            : std::upper_bound(start_.begin(), start_.end() - 1, static_cast<std::int32_t>(e1)) - start_.begin() - 1;
    double* F = tid == 0 ? force.data() : tforce_[tid].data();
    double* T = tid == 0 ? torque.data() : ttorque_[tid].data();
    std::fill(F, F + 3 * n, 0.0);
    std::fill(T, T + 3 * n, 0.0);
    double diss = 0;
    PairBatch b;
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
    Eigen::Index ia = ic;  // stage 1's grain
    for (std::int32_t kb = kbeg; kb < kend; kb += kBatch) {
      const std::int32_t ke = std::min<std::int32_t>(kb + kBatch, kend);
      // stage 1: gather entries [kb, ke)
      for (std::int32_t k = kb; k < ke; ++k) {
        while (start_[ia + 1] <= k) ++ia;
        const Eigen::Index i = ia;
        const std::int32_t j = nb_j_[k];
        const int c = k - kb;
        double d0 = x[3 * i] - x[3 * j], d1 = x[3 * i + 1] - x[3 * j + 1], d2 = x[3 * i + 2] - x[3 * j + 2];
        if constexpr (Periodic) {
          const double* sh = &shift[3 * nb_img_[k]];
          d0 -= sh[0];
          d1 -= sh[1];
          d2 -= sh[2];
        }
        b.d[0][c] = d0;
        b.d[1][c] = d1;
        b.d[2][c] = d2;
        b.dist2[c] = d0 * d0 + d1 * d1 + d2 * d2;
        b.ri[c] = r[i];
        b.rj[c] = r[j];
        for (int q = 0; q < 3; ++q) {
          b.dv[q][c] = v[3 * i + q] - v[3 * j + q];
          b.wi[q][c] = w[3 * i + q];
          b.wj[q][c] = w[3 * j + q];
        }
        b.r_star[c] = pair_const_[k].r_star;
        b.damping[c] = pair_const_[k].damping;
        for (int q = 0; q < kHist; ++q) b.h[q][c] = hist_[kHist * k + q];
      }
      // stage 2: the law, vectorised over the entries
      evaluate_batch(law, b, ke - kb, dt);
      // stage 3: sums in list order
      for (std::int32_t k = kb; k < ke; ++k) {
        while (start_[ic + 1] <= k) close_grain();
        const int c = k - kb;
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

void DemSystem::compute_forces(double dt, bool record) {
  const Eigen::Index n = position.cols();
  if (rebuild_needed_ || x_ref_.cols() != n) rebuild();
  const int nt = thread_count(n);
  ensure_buffers(nt);  // (each thread of pair_forces zeroes its own buffers)
  if (record) std::fill(touching_.begin(), touching_.end(), 0);
  // one dispatch on the law per evaluation; its kernel inlines into the loop
  std::visit(
      [&](const auto& law) {
        using Law = std::decay_t<decltype(law)>;
        if (record) {
          if (cfg_.periodic)
            pair_forces<Law, true, true>(law, dt);
          else
            pair_forces<Law, false, true>(law, dt);
        } else {
          if (cfg_.periodic)
            pair_forces<Law, true, false>(law, dt);
          else
            pair_forces<Law, false, false>(law, dt);
        }
      },
      cfg_.grain_grain);
  double diss = 0;
  for (int t = 0; t < nt; ++t) diss += tdiss_[8 * t];
  const double pdiss =
      std::visit([&](const auto& law) { return reduce_and_platen_forces(law, dt, record, nt); }, cfg_.grain_platen);
  dissipated_ += diss + pdiss;
}

template <class Law>
double DemSystem::reduce_and_platen_forces(const Law& law, double dt, bool record, int nt) {
  // reduce the per-thread buffers, then the platens (each touches only grain i)
  const Eigen::Index n = position.cols();
  const bool bot = cfg_.bottom_platen && !cfg_.periodic, top = cfg_.top_platen && !cfg_.periodic;
  if (nt == 1 && !bot && !top) {  // nothing to reduce, no platen (the periodic bench scene)
    if (record) std::fill(plat_touch_.begin(), plat_touch_.end(), 0);
    bottom_force = top_force = Eigen::Vector3d::Zero();
    bottom_stiffness_ = top_stiffness_ = 0;
    return 0;
  }
  double fb[3] = {0, 0, 0}, ftp[3] = {0, 0, 0}, pdiss = 0, kb = 0, ktop = 0;
#pragma omp parallel if (nt > 1)
  {
    double lb[3] = {0, 0, 0}, lt[3] = {0, 0, 0}, ld = 0, lkb = 0, lkt = 0;
#pragma omp for schedule(static) nowait
    for (Eigen::Index i = 0; i < n; ++i) {
      for (int t = 1; t < nt; ++t) {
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
        fb[d] += lb[d];
        ftp[d] += lt[d];
      }
      pdiss += ld;
      kb += lkb;
      ktop += lkt;
    }
  }
  bottom_force = Eigen::Vector3d(fb[0], fb[1], fb[2]);
  top_force = Eigen::Vector3d(ftp[0], ftp[1], ftp[2]);
  bottom_stiffness_ = kb;
  top_stiffness_ = ktop;
  return pdiss;
}

// --- diagnostics ----------------------------------------------------------------------------

double DemSystem::kinetic_energy() const {
  double e = 0;
  for (Eigen::Index i = 0; i < position.cols(); ++i)
    e += 0.5 * mass[i] * velocity.col(i).squaredNorm() + 0.5 / inv_inertia_[i] * angular_velocity.col(i).squaredNorm();
  return e;
}

Eigen::Vector3d DemSystem::entry_branch(Eigen::Index i, std::int32_t k) const {
  Eigen::Vector3d d = position.col(i) - position.col(nb_j_[k]);
  if (cfg_.periodic) {
    const int c = nb_img_[k];
    d[0] -= (c % 3 - 1) * box_len_[0];
    d[1] -= ((c / 3) % 3 - 1) * box_len_[1];
    d[2] -= (c / 9 - 1) * box_len_[2];
  }
  return d;
}

double DemSystem::entry_overlap(Eigen::Index i, std::int32_t k) const {
  return radius[i] + radius[nb_j_[k]] - entry_branch(i, k).norm();
}

double DemSystem::elastic_energy() const {
  double e = 0;
  const Eigen::Index n = position.cols();
  if (start_.size() != static_cast<std::size_t>(n) + 1) return 0;
  for (Eigen::Index i = 0; i < n; ++i)
    for (std::int32_t k = start_[i]; k < start_[i + 1]; ++k) {
      const std::int32_t j = nb_j_[k];
      const double delta = entry_overlap(i, k);
      if (delta <= 0) continue;
      const double rstar = radius[i] * radius[j] / (radius[i] + radius[j]);
      std::visit([&](const auto& law) { law.add_stored_energy(rstar, delta, &hist_[kHist * k], e); }, cfg_.grain_grain);
    }
  if (!cfg_.periodic)
    for (Eigen::Index i = 0; i < n; ++i)
      for (int side = 0; side < 2; ++side) {
        if ((side == 0 && !cfg_.bottom_platen) || (side == 1 && !cfg_.top_platen)) continue;
        const double gap = side == 0 ? position(2, i) - bottom_z : top_z - position(2, i);
        const double delta = radius[i] - gap;
        if (delta <= 0) continue;
        const double h[contact::kMaxHistory] = {plat_hist_(3 * side, i), plat_hist_(3 * side + 1, i), 0,
                                                plat_hist_(3 * side + 2, i)};
        std::visit([&](const auto& law) { law.add_stored_energy(radius[i], delta, h, e); }, cfg_.grain_platen);
      }
  return e;
}

std::size_t DemSystem::contact_count() const {
  return static_cast<std::size_t>(std::count(touching_.begin(), touching_.end(), 1));
}

void DemSystem::grain_grain_forces(ForceSet& out) const {
  const std::size_t m = contact_count();
  out.resize(m, true);
  std::size_t c = 0;
  for (Eigen::Index i = 0; i < position.cols(); ++i)
    for (std::int32_t k = start_[i]; k < start_[i + 1]; ++k) {
      if (!touching_[k]) continue;
      const std::int32_t j = nb_j_[k];
      const Eigen::Vector3d d = entry_branch(i, k);
      const double dist = d.norm(), delta = radius[i] + radius[j] - dist;
      const Eigen::Vector3d nrm = d / dist;
      out.force.col(c) = Eigen::Vector3d(rec_force_[3 * k], rec_force_[3 * k + 1], rec_force_[3 * k + 2]);
      out.point.col(c) = position.col(i) - (radius[i] - 0.5 * delta) * nrm;
      out.branch.col(c) = -d;  // x_j - x_i
      out.body[c] = i;
      out.other[c] = j;
      ++c;
    }
}

void DemSystem::platen_grain_forces(ForceSet& out) const {
  std::size_t m = 0;
  for (std::uint8_t t : plat_touch_) m += (t & 1) + ((t >> 1) & 1);
  out.resize(m, false);
  std::size_t c = 0;
  for (int side = 0; side < 2; ++side)
    for (Eigen::Index i = 0; i < position.cols(); ++i) {
      if (!((plat_touch_[i] >> side) & 1)) continue;
      const double nz = side == 0 ? 1.0 : -1.0;
      const double gap = side == 0 ? position(2, i) - bottom_z : top_z - position(2, i);
      const double delta = radius[i] - gap;
      out.force.col(c) = (side == 0 ? rec_bottom_ : rec_top_).col(i);
      out.point.col(c) = position.col(i) - Eigen::Vector3d(0, 0, (radius[i] - 0.5 * delta) * nz);
      out.body[c] = i;
      out.other[c] = side;
      ++c;
    }
}

double DemSystem::mean_contact_force() const {
  double s = 0;
  std::size_t m = 0;
  for (std::size_t k = 0; k < touching_.size(); ++k)
    if (touching_[k]) {
      s += std::sqrt(rec_force_[3 * k] * rec_force_[3 * k] + rec_force_[3 * k + 1] * rec_force_[3 * k + 1] +
                     rec_force_[3 * k + 2] * rec_force_[3 * k + 2]);
      ++m;
    }
  for (Eigen::Index i = 0; i < position.cols(); ++i) {
    if (plat_touch_[i] & 1) {
      s += rec_bottom_.col(i).norm();
      ++m;
    }
    if (plat_touch_[i] & 2) {
      s += rec_top_.col(i).norm();
      ++m;
    }
  }
  return m ? s / static_cast<double>(m) : 0.0;
}

// --- restart -----------------------------------------------------------------------------

double DemSystem::restored_kt(Eigen::Index i, std::int32_t k) const {
  const double delta = entry_overlap(i, k);
  if (!(delta > 0)) return 0.0;
  return std::visit([&](const auto& law) { return law.tangential_stiffness_at(pair_const_[k].r_star, delta); },
                    cfg_.grain_grain);
}

void DemSystem::save_restart(std::map<std::string, Eigen::MatrixXd>& out) const {
  std::size_t m = 0;
  for (std::size_t k = 0; k < nb_j_.size(); ++k)
    if (hist_[kHist * k] != 0 || hist_[kHist * k + 1] != 0 || hist_[kHist * k + 2] != 0) ++m;
  Eigen::MatrixXd pairs(7, static_cast<Eigen::Index>(m));  // i, j, image, xi (3), k_t of the last step
  Eigen::Index c = 0;
  for (Eigen::Index i = 0; i < position.cols(); ++i)
    for (std::int32_t k = start_[i]; k < start_[i + 1]; ++k) {
      if (hist_[kHist * k] == 0 && hist_[kHist * k + 1] == 0 && hist_[kHist * k + 2] == 0) continue;
      pairs(0, c) = static_cast<double>(i);
      pairs(1, c) = nb_j_[k];
      pairs(2, c) = nb_img_[k];
      for (int d = 0; d < kHist; ++d) pairs(3 + d, c) = hist_[kHist * k + d];
      ++c;
    }
  out["tangential_springs"] = pairs;
  out["platen_springs"] = plat_hist_;
  out["torque"] = torque;
  Eigen::MatrixXd misc(1, 1);
  misc(0, 0) = dissipated_;
  out["grain_dissipated"] = misc;
}

void DemSystem::load_restart(const std::map<std::string, Eigen::MatrixXd>& in) {
  auto get = [&](const char* k) -> const Eigen::MatrixXd& {
    auto it = in.find(k);
    if (it == in.end()) throw InputError("", std::string("restart: missing ") + k);
    return it->second;
  };
  const Eigen::Index n = position.cols();
  const Eigen::MatrixXd& t = get("torque");
  const Eigen::MatrixXd& ph = get("platen_springs");
  if (t.rows() != 3 || t.cols() != n || ph.rows() != 6 || ph.cols() != n)
    throw InputError("", "restart: torque/platen_springs do not match the grain count");
  torque = t;
  plat_hist_ = ph;
  dissipated_ = get("grain_dissipated")(0, 0);
  // build the list now from the restored positions, then put the springs back
  start_.assign(static_cast<std::size_t>(n) + 1, 0);
  nb_j_.clear();
  nb_img_.clear();
  hist_.clear();
  rebuild();
  const Eigen::MatrixXd& p = get("tangential_springs");
  if (p.rows() != 6 && p.rows() != 7) throw InputError("", "restart: tangential_springs must have 7 rows");
  for (Eigen::Index c = 0; c < p.cols(); ++c) {
    const auto i = static_cast<std::int32_t>(p(0, c)), j = static_cast<std::int32_t>(p(1, c));
    const auto img = static_cast<std::int8_t>(p(2, c));
    if (i < 0 || i >= n) throw InputError("", "restart: tangential_springs: grain index out of range");
    bool found = false;
    for (std::int32_t k = start_[i]; k < start_[i + 1]; ++k)
      if (nb_j_[k] == j && nb_img_[k] == img) {
        for (int d = 0; d < 3; ++d) hist_[kHist * k + d] = p(3 + d, c);
        // runs written before k_t was kept: the stiffness at the restored overlap
        hist_[kHist * k + 3] = p.rows() == 7 ? p(6, c) : restored_kt(i, k);
        found = true;
        break;
      }
    if (!found)
      throw InputError("", "restart: tangential spring of pair (" + std::to_string(i) + ", " + std::to_string(j) +
                               ") not in the neighbour list");
  }
}

}  // namespace tx::sim
