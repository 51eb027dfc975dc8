#include "sim/dem_system.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "core/error.hpp"
#include "sim/dem_system_detail.hpp"

namespace tx::sim {

using detail::kHist;
using detail::kParallelMin;

namespace {
inline int image_code(int sx, int sy, int sz) { return (sx + 1) + 3 * (sy + 1) + 9 * (sz + 1); }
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
  nb_i_.clear();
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
  std::vector<std::int32_t> new_j(m), new_i(m);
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
      new_i[k] = static_cast<std::int32_t>(i);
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
  nb_i_.swap(new_i);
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
  nb_i_.clear();
  nb_img_.clear();
  hist_.clear();
  rebuild_needed_ = true;
  return perm;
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
  nb_i_.clear();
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
