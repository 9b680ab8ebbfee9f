#include "rt/plant/modal_plant.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <numeric>

#include "rt/core/error.hpp"

namespace amb::plant {

namespace kernel {
void step_generic(const ModalPlant::Kernel& k) noexcept;
void step_avx2(const ModalPlant::Kernel& k) noexcept;
bool avx2_available() noexcept;
}  // namespace kernel

bool cpu_has_avx2_fma() noexcept { return kernel::avx2_available(); }

namespace {

// Acceptance of a decomposition: the residual of Ad V = V Lambda relative to
// ||Ad|| ||V|| (a backward-stable eigensolver gives ~1e-15), and cond(V)
// (rounding in z = V^-1 x grows by at most this much).
constexpr double kMaxResidual = 1e-11;
constexpr double kMaxCondition = 1e8;

struct Decomposition {
  Mat V;                     // N x N, x = V z
  Vec diag, off;             // per z state
  std::vector<int> partner;  // per z state
};

// Connected parts of a square matrix's sparsity (i ~ j when A(i, j) or A(j, i) != 0).
std::vector<std::vector<int>> independent_parts(const Mat& A) {
  const int n = static_cast<int>(A.rows());
  std::vector<int> parent(static_cast<size_t>(n));
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](int i) {
    while (parent[static_cast<size_t>(i)] != i) i = parent[static_cast<size_t>(i)] = parent[static_cast<size_t>(parent[static_cast<size_t>(i)])];
    return i;
  };
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      if (A(i, j) != 0.0) parent[static_cast<size_t>(find(i))] = find(j);
  std::vector<std::vector<int>> parts;
  std::vector<int> part_of(static_cast<size_t>(n), -1);
  for (int i = 0; i < n; ++i) {
    const int r = find(i);
    if (part_of[static_cast<size_t>(r)] < 0) {
      part_of[static_cast<size_t>(r)] = static_cast<int>(parts.size());
      parts.emplace_back();
    }
    parts[static_cast<size_t>(part_of[static_cast<size_t>(r)])].push_back(i);
  }
  return parts;
}

// Appends an eigenpair (lambda, v) as one real column (real lambda) or two
// (Re v, Im v with the block [[a, b], [-b, a]]).
void append_pair(Decomposition& d, int& col, std::complex<double> lambda, const CVec& v) {
  const CVec w = v / v.norm();
  if (lambda.imag() == 0.0) {
    d.V.col(col) = w.real();
    d.diag(col) = lambda.real();
    d.off(col) = 0.0;
    d.partner[static_cast<size_t>(col)] = col;
    ++col;
    return;
  }
  d.V.col(col) = w.real();
  d.V.col(col + 1) = w.imag();
  d.diag(col) = d.diag(col + 1) = lambda.real();
  d.off(col) = lambda.imag();
  d.off(col + 1) = -lambda.imag();
  d.partner[static_cast<size_t>(col)] = col + 1;
  d.partner[static_cast<size_t>(col + 1)] = col;
  col += 2;
}

// The lag states' structure the closed forms below rely on (exact zeros).
void check_lag_structure(const Mat& Ad, const std::vector<int>& sources, const std::vector<int>& sinks) {
  const Eigen::Index N = Ad.rows();
  for (int c : sources)
    for (Eigen::Index j = 0; j < N; ++j)
      if (j != c && Ad(c, j) != 0.0) throw ConfigError("/modal", "an amplifier-lag state is driven by another state");
  for (int s : sinks)
    for (Eigen::Index i = 0; i < N; ++i)
      if (i != s && Ad(i, s) != 0.0) throw ConfigError("/modal", "a sensor-lag state drives another state");
}

// Eigenpairs of the mechanical block, part by part, extended to the sinks:
// v_S = (lambda I - D_S)^-1 Ad(S, M) u.
void mechanical_pairs(const Mat& Ad, int n_mech, const std::vector<int>& sinks, Decomposition& d, int& col) {
  const Mat Amm = Ad.topLeftCorner(n_mech, n_mech);
  for (const auto& part : independent_parts(Amm)) {
    const auto m = static_cast<Eigen::Index>(part.size());
    Mat sub(m, m);
    for (Eigen::Index i = 0; i < m; ++i)
      for (Eigen::Index j = 0; j < m; ++j) sub(i, j) = Amm(part[static_cast<size_t>(i)], part[static_cast<size_t>(j)]);
    Eigen::EigenSolver<Mat> es(sub, true);
    if (es.info() != Eigen::Success) throw ConfigError("/modal", "eigensolver failed on the mechanical block");
    for (Eigen::Index j = 0; j < m; ++j) {
      const std::complex<double> lambda = es.eigenvalues()(j);
      if (lambda.imag() < 0.0) continue;  // the conjugate of the pair taken just before
      CVec v = CVec::Zero(Ad.rows());
      for (Eigen::Index i = 0; i < m; ++i) v(part[static_cast<size_t>(i)]) = es.eigenvectors()(i, j);
      if (lambda.imag() == 0.0) v = v.real().cast<cdouble>();
      for (int s : sinks) {
        cdouble acc = 0.0;
        for (int i = 0; i < n_mech; ++i) acc += Ad(s, i) * v(i);
        v(s) = acc / (lambda - Ad(s, s));
      }
      append_pair(d, col, lambda, v);
    }
  }
}

// Sources (amplifier lags, eigenvalue mu = Ad(c, c)): v = e_c + (mu I - Amm)^-1 Ad(M, c) + sink part;
// sinks (sensor lags): e_s.
void lag_pairs(const Mat& Ad, int n_mech, const std::vector<int>& sources, const std::vector<int>& sinks,
               Decomposition& d, int& col) {
  const Eigen::Index N = Ad.rows();
  const Mat Amm = Ad.topLeftCorner(n_mech, n_mech);
  for (int c : sources) {
    const double mu = Ad(c, c);
    const Mat Sh = mu * Mat::Identity(n_mech, n_mech) - Amm;
    Vec v = Vec::Zero(N);
    v(c) = 1.0;
    v.head(n_mech) = Sh.fullPivLu().solve(Ad.col(c).head(n_mech));
    for (int s : sinks) {
      double acc = Ad(s, c);
      for (int i = 0; i < n_mech; ++i) acc += Ad(s, i) * v(i);
      v(s) = acc / (mu - Ad(s, s));
    }
    append_pair(d, col, mu, v.cast<cdouble>());
  }
  for (int s : sinks) {
    Vec v = Vec::Zero(N);
    v(s) = 1.0;
    append_pair(d, col, Ad(s, s), v.cast<cdouble>());
  }
}

// Diagonal similarity by powers of two (LAPACK gebal's scaling, without the
// permutation): row and column norms of D A D^-1 brought to the same size.
// Modal positions and velocities differ by the mode's frequency (up to 1e4
// here), and an eigenbasis of the unbalanced map is that much worse
// conditioned. Powers of two make the scaling exact.
Vec balancing(const Mat& A) {
  const Eigen::Index N = A.rows();
  Vec d = Vec::Ones(N);
  Mat B = A;
  for (int sweep = 0; sweep < 100; ++sweep) {
    bool changed = false;
    for (Eigen::Index i = 0; i < N; ++i) {
      // Off-diagonal norms of column and row i.
      const double dii = B(i, i) * B(i, i);
      const double cc = std::sqrt(std::max(0.0, B.col(i).squaredNorm() - dii));
      const double rr = std::sqrt(std::max(0.0, B.row(i).squaredNorm() - dii));
      if (cc == 0.0 || rr == 0.0) continue;
      double f = 1.0, cs = cc, rs = rr;
      while (cs < rs / 2) {
        cs *= 2;
        rs /= 2;
        f *= 2;
      }
      while (cs > rs * 2) {
        cs /= 2;
        rs *= 2;
        f /= 2;
      }
      if ((cs + rs) < 0.95 * (cc + rr)) {
        d(i) *= f;
        B.col(i) *= f;
        B.row(i) /= f;
        changed = true;
      }
    }
    if (!changed) break;
  }
  return d;  // B = D^-1 A D with D = diag(d)
}

Decomposition decompose_balanced(const Mat& Ad, const PlantLayout& lay, double& residual, double& condition);

ModalPlant::SparseRows sparse_rows(const Mat& A) {
  ModalPlant::SparseRows s;
  s.ptr.push_back(0);
  for (Eigen::Index r = 0; r < A.rows(); ++r) {
    for (Eigen::Index c = 0; c < A.cols(); ++c)
      if (A(r, c) != 0.0) {
        s.col.push_back(static_cast<int>(c));
        s.val.push_back(A(r, c));
      }
    s.ptr.push_back(static_cast<int>(s.col.size()));
  }
  return s;
}

Decomposition decompose(const Mat& Ad, const PlantLayout& lay, double& residual, double& condition) {
  const Vec d = balancing(Ad);
  const Mat B = d.cwiseInverse().asDiagonal() * Ad * d.asDiagonal();
  Decomposition out = decompose_balanced(B, lay, residual, condition);
  out.V = d.asDiagonal() * out.V;  // Ad (D V) = (D V) Lambda
  return out;
}

Decomposition decompose_balanced(const Mat& Ad, const PlantLayout& lay, double& residual, double& condition) {
  const int N = lay.n_states, n_mech = 2 * lay.n;
  std::vector<int> sources, sinks;
  for (int c = 0; c < lay.nc; ++c) {
    if (lay.amplifier_lag) sources.push_back(lay.coil_offset + c);
    if (lay.sensor_lag) sinks.push_back(lay.sensor_offset + c);
  }
  check_lag_structure(Ad, sources, sinks);
  Decomposition d;
  d.V = Mat::Zero(N, N);
  d.diag = Vec::Zero(N);
  d.off = Vec::Zero(N);
  d.partner.assign(static_cast<size_t>(N), 0);
  int col = 0;
  mechanical_pairs(Ad, n_mech, sinks, d, col);
  lag_pairs(Ad, n_mech, sources, sinks, d, col);
  if (col != N) throw ConfigError("/modal", "the eigenvalues do not come in whole conjugate pairs");
  Mat VL = Mat::Zero(N, N);  // V Lambda
  for (int j = 0; j < N; ++j) VL.col(j) = d.diag(j) * d.V.col(j);
  for (int j = 0; j < N; ++j)
    if (d.partner[static_cast<size_t>(j)] != j) VL.col(d.partner[static_cast<size_t>(j)]) += d.off(j) * d.V.col(j);
  residual = (Ad * d.V - VL).norm() / (Ad.norm() * d.V.norm());
  const Eigen::FullPivLU<Mat> lu(d.V);
  condition = lu.rank() < N ? INFINITY : d.V.lpNorm<1>() * lu.inverse().lpNorm<1>();
  if (!(residual < kMaxResidual) || !(condition < kMaxCondition))
    throw ConfigError("/modal", "no well-conditioned modal form of the one-tick map (residual " +
                                    std::to_string(residual) + ", cond " + std::to_string(condition) + ")");
  return d;
}

}  // namespace

void ModalPlant::configure(const LinearPlant& dense, double speed_rad_s, int lanes, KernelIsa isa) {
  if (!dense.configured()) throw ConfigError("", "the dense plant is not configured");
  if (lanes < 1) throw ConfigError("/lanes", "must be >= 1");
  const int g = dense.exact_grid_index(speed_rad_s);
  if (g < 0) throw ConfigError("/speed", "the modal plant needs a speed-table entry (the dense step interpolates here)");
  if (isa == KernelIsa::kAuto) isa = cpu_has_avx2_fma() ? KernelIsa::kAvx2 : KernelIsa::kGeneric;
  if (isa == KernelIsa::kAvx2 && !cpu_has_avx2_fma()) throw ConfigError("/isa", "this CPU has no AVX2 + FMA");
  const LinearPlant::TickMap m = dense.tick_map(g);
  lay_ = *m.layout;
  n_ = lay_.n_states;
  lanes_ = lanes;
  isa_ = isa;
  kernel_ = isa == KernelIsa::kAvx2 ? &kernel::step_avx2 : &kernel::step_generic;
  ts_ = m.ts_s;
  speed_ = speed_rad_s;
  const Mat W = m.W();
  const Decomposition d = decompose(W.leftCols(n_), lay_, residual_, condition_);
  Vmat_ = d.V;
  diag_.assign(d.diag.data(), d.diag.data() + n_);
  off_.assign(d.off.data(), d.off.data() + n_);
  partner_ = d.partner;
  const Mat Vinv = d.V.fullPivLu().inverse();
  nu_ = lay_.split_delay ? 2 * lay_.nc : lay_.nc;
  F_ = sparse_rows(Vinv * W.middleCols(m.col_u, nu_));
  n_common_ = m.n_cols - m.col_step;
  Fc_ = Vinv * W.rightCols(n_common_);
  unbalance_ = m.unbalance;
  residual_on_ = m.residual;
  steps_ = *m.steps;
  sines_ = *m.sines;
  build_outputs(m, d.V);
  stride_ = (lanes_ + kLaneChunk - 1) / kLaneChunk * kLaneChunk;
  z_.assign(static_cast<size_t>(n_) * static_cast<size_t>(stride_), 0.0);
  zn_ = z_;
  u_.assign(static_cast<size_t>(nu_) * static_cast<size_t>(stride_), 0.0);
  y_.assign(static_cast<size_t>(rows_) * static_cast<size_t>(stride_), 0.0);
  wc_ = Vec::Zero(n_common_);
  g_ = Vec::Zero(n_);
  yc_ = Vec::Zero(rows_ + lay_.nc);
  reset();
}

// Output rows [sensors; coil currents; monitored] (+ actuators for output()):
// H = C V with the coil-current feedthrough folded in (amplifier lag: the coil
// current is a state) or as D on the held command (no lag).
void ModalPlant::build_outputs(const LinearPlant::TickMap& m, const Mat& V) {
  const int nc = lay_.nc, nm = lay_.nm;
  rows_ = 2 * nc + nm;
  const Mat& C = *m.c_out;  // rows: sensors, actuators, monitored
  // Dense output row for each of ours (sensors, -1 = coil, monitored, actuators).
  std::vector<int> src(static_cast<size_t>(rows_ + nc));
  for (int c = 0; c < nc; ++c) {
    src[static_cast<size_t>(c)] = c;
    src[static_cast<size_t>(nc + c)] = -1;
    src[static_cast<size_t>(rows_ + c)] = nc + c;
  }
  for (int j = 0; j < nm; ++j) src[static_cast<size_t>(2 * nc + j)] = 2 * nc + j;
  const int all = rows_ + nc;
  Mat Cx = Mat::Zero(all, n_), Du = Mat::Zero(all, nu_);
  res_step_ = Mat::Zero(all, static_cast<Eigen::Index>(steps_.size()));
  res_sine_ = Mat::Zero(all, static_cast<Eigen::Index>(sines_.size()));
  res_unb_re_ = Vec::Zero(all);
  res_unb_im_ = Vec::Zero(all);
  for (int r = 0; r < all; ++r) {
    const int s = src[static_cast<size_t>(r)];
    if (s < 0) {  // coil current
      const int c = r - nc;
      if (lay_.amplifier_lag) Cx(r, lay_.coil_offset + c) = 1.0;
      else Du(r, c) = 1.0;
      continue;
    }
    Cx.row(r) = C.row(s);
    if (!m.residual) continue;
    for (int c = 0; c < nc; ++c) {
      if (lay_.amplifier_lag) Cx(r, lay_.coil_offset + c) += (*m.res_cur)(s, c);
      else Du(r, c) += (*m.res_cur)(s, c);
    }
    res_step_.row(r) = m.res_step->row(s);
    res_sine_.row(r) = m.res_sine->row(s);
    res_unb_re_(r) = (*m.res_unb_re)(s);
    res_unb_im_(r) = (*m.res_unb_im)(s);
  }
  const Mat H = Cx * V;
  H_ = sparse_rows(H.topRows(rows_));
  D_ = sparse_rows(Du.topRows(rows_));
  Hact_ = H.bottomRows(nc);
  Dact_ = Du.bottomRows(nc).leftCols(nc);
}

void ModalPlant::reset() noexcept {
  std::fill(z_.begin(), z_.end(), 0.0);
  std::fill(zn_.begin(), zn_.end(), 0.0);
  std::fill(u_.begin(), u_.end(), 0.0);
  std::fill(y_.begin(), y_.end(), 0.0);
  k_ = 0;
  theta_ = 0.0;
}

void ModalPlant::set_current(int lane, const std::array<double, kMaxChannels>& late,
                             const std::array<double, kMaxChannels>& early) noexcept {
  for (int c = 0; c < lay_.nc; ++c) {
    u_[idx(c, lane)] = late[static_cast<size_t>(c)];
    if (lay_.split_delay) u_[idx(lay_.nc + c, lane)] = early[static_cast<size_t>(c)];
  }
}

// The exogenous inputs of the tick starting at t, as LinearPlant::step builds them.
void ModalPlant::common_inputs(double t) noexcept {
  int e = 0;
  for (const auto& s : steps_) wc_(e++) = t >= s.t_on_s - 1e-12 * ts_ ? s.amplitude_n : 0.0;
  if (unbalance_) {
    const double a = speed_ * speed_;
    wc_(e++) = a * std::cos(theta_);
    wc_(e++) = a * std::sin(theta_);
  }
  for (const auto& s : sines_) {
    const bool on = t >= s.t_on_s - 1e-12 * ts_;
    const double ph = 2 * kPi * s.frequency_hz * t + s.phase_rad;
    wc_(e++) = on ? s.amplitude_n * std::cos(ph) : 0.0;
    wc_(e++) = on ? s.amplitude_n * std::sin(ph) : 0.0;
  }
  g_.noalias() = Fc_ * wc_;
}

// The static-correction feedthrough of the exogenous forces at t_{k+1}^-, as
// LinearPlant::step adds it (theta_ already advanced).
void ModalPlant::common_feedthrough(double t, double t1) noexcept {
  yc_.setZero();
  if (!residual_on_) return;
  if (unbalance_) {
    const double a = speed_ * speed_, cs = a * std::cos(theta_), sn = a * std::sin(theta_);
    yc_ += res_unb_re_ * cs - res_unb_im_ * sn;
  }
  for (size_t j = 0; j < steps_.size(); ++j)
    if (t >= steps_[j].t_on_s - 1e-12 * ts_) yc_ += res_step_.col(static_cast<Eigen::Index>(j)) * steps_[j].amplitude_n;
  for (size_t j = 0; j < sines_.size(); ++j) {
    const auto& sd = sines_[j];
    if (!(t >= sd.t_on_s - 1e-12 * ts_)) continue;
    yc_ += res_sine_.col(static_cast<Eigen::Index>(j)) * (sd.amplitude_n * std::cos(2 * kPi * sd.frequency_hz * t1 + sd.phase_rad));
  }
}

StepStatus ModalPlant::step() noexcept {
  if (lanes_ == 0) return StepStatus::kNotConfigured;
  for (double v : u_)
    if (!std::isfinite(v)) return StepStatus::kNonFinite;
  const double t = static_cast<double>(k_) * ts_;
  if (n_common_ > 0) common_inputs(t);
  theta_ = advance_rotor_angle(theta_, speed_, ts_);
  ++k_;
  common_feedthrough(t, static_cast<double>(k_) * ts_);
  Kernel k;
  k.n = n_;
  k.stride = stride_;
  k.rows = rows_;
  k.diag = diag_.data();
  k.off = off_.data();
  k.partner = partner_.data();
  k.F_ptr = F_.ptr.data();
  k.F_col = F_.col.data();
  k.F_val = F_.val.data();
  k.H_ptr = H_.ptr.data();
  k.H_col = H_.col.data();
  k.H_val = H_.val.data();
  k.D_ptr = D_.ptr.data();
  k.D_col = D_.col.data();
  k.D_val = D_.val.data();
  k.g = g_.data();
  k.yc = yc_.data();
  k.z = z_.data();
  k.zn = zn_.data();
  k.u = u_.data();
  k.y = y_.data();
  kernel_(k);
  z_.swap(zn_);
  return StepStatus::kOk;
}

void ModalPlant::output(int lane, PlantOutput& out) const noexcept {
  begin_output(out, static_cast<double>(k_) * ts_, speed_, theta_);
  if (lanes_ == 0) return;
  const int nc = lay_.nc;
  for (int c = 0; c < nc; ++c) {
    out.sensor_m[static_cast<size_t>(c)] = sensor(lane, c);
    out.coil_current_A[static_cast<size_t>(c)] = coil_current(lane, c);
    double a = yc_(rows_ + c);
    for (int i = 0; i < n_; ++i) a += Hact_(c, i) * z_[idx(i, lane)];
    for (int j = 0; j < nc; ++j) a += Dact_(c, j) * u_[idx(j, lane)];
    out.actuator_m[static_cast<size_t>(c)] = a;
  }
  for (int j = 0; j < lay_.nm; ++j) out.monitored_m[static_cast<size_t>(j)] = monitored(lane, j);
}

Vec ModalPlant::dense_state(int lane) const {
  Vec z(n_);
  for (int i = 0; i < n_; ++i) z(i) = z_[idx(i, lane)];
  return Vmat_ * z;
}

}  // namespace amb::plant
