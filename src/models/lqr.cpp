#include "tandem/models/lqr.h"

#include <fmt/format.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <complex>
#include <vector>

namespace tandem::models {
namespace {

Error CareError(std::string why) {
  return Error{.what = "cannot solve the Riccati equation", .where = "SolveCare", .why = why};
}

// Aᵀ P + P A − P B R⁻¹ Bᵀ P + Q
Eigen::MatrixXd CareResidual(const Eigen::MatrixXd& a, const Eigen::MatrixXd& s,
                             const Eigen::MatrixXd& q, const Eigen::MatrixXd& p) {
  return a.transpose() * p + p * a - p * s * p + q;
}

}  // namespace

double SpectralAbscissa(const Eigen::MatrixXd& m) {
  const Eigen::VectorXcd ev = Eigen::EigenSolver<Eigen::MatrixXd>(m, false).eigenvalues();
  double worst = -std::numeric_limits<double>::infinity();
  for (Eigen::Index i = 0; i < ev.size(); ++i) worst = std::max(worst, ev[i].real());
  return worst;
}

Eigen::MatrixXd SolveLyapunov(const Eigen::MatrixXd& f, const Eigen::MatrixXd& c) {
  const Eigen::Index n = f.rows();
  // column-major vec: vec(Fᵀ X) = (I ⊗ Fᵀ) vec X, vec(X F) = (Fᵀ ⊗ I) vec X
  Eigen::MatrixXd big = Eigen::MatrixXd::Zero(n * n, n * n);
  for (Eigen::Index i = 0; i < n; ++i) {
    big.block(i * n, i * n, n, n) += f.transpose();
    for (Eigen::Index j = 0; j < n; ++j) {
      big.block(i * n, j * n, n, n).diagonal().array() += f(j, i);
    }
  }
  const Eigen::VectorXd rhs = -Eigen::Map<const Eigen::VectorXd>(c.data(), n * n);
  const Eigen::VectorXd x = big.partialPivLu().solve(rhs);
  Eigen::MatrixXd out = Eigen::Map<const Eigen::MatrixXd>(x.data(), n, n);
  return 0.5 * (out + out.transpose());
}

Result<CareSolution> SolveCare(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b,
                               const Eigen::MatrixXd& q, const Eigen::MatrixXd& r) {
  const Eigen::Index n = a.rows();
  const Eigen::Index m = b.cols();
  if (n == 0 || a.cols() != n || b.rows() != n || q.rows() != n || q.cols() != n || r.rows() != m ||
      r.cols() != m || m == 0) {
    return CareError(fmt::format("sizes disagree: A {}x{}, B {}x{}, Q {}x{}, R {}x{}", a.rows(),
                                 a.cols(), b.rows(), b.cols(), q.rows(), q.cols(), r.rows(),
                                 r.cols()));
  }
  const Eigen::LLT<Eigen::MatrixXd> r_llt(0.5 * (r + r.transpose()));
  if (r_llt.info() != Eigen::Success) return CareError("R is not positive definite");
  const Eigen::MatrixXd r_inv_bt = r_llt.solve(b.transpose());  // R⁻¹ Bᵀ (m x n)
  const Eigen::MatrixXd s = b * r_inv_bt;                       // B R⁻¹ Bᵀ (n x n)

  // the Hamiltonian and its stable invariant subspace (eigenvector method)
  Eigen::MatrixXd h(2 * n, 2 * n);
  h << a, -s, -q, -a.transpose();
  const Eigen::EigenSolver<Eigen::MatrixXd> eig(h, true);
  if (eig.info() != Eigen::Success) return CareError("the Hamiltonian's eigensolver failed");
  const double scale = std::max(1.0, h.cwiseAbs().maxCoeff());
  std::vector<Eigen::Index> stable;
  for (Eigen::Index i = 0; i < 2 * n; ++i) {
    const double re = eig.eigenvalues()[i].real();
    if (std::abs(re) <= 1e-10 * scale) {
      return CareError(
          "the Hamiltonian has an eigenvalue on the imaginary axis: (A, B) is not stabilizable or "
          "(A, Q) is not detectable");
    }
    if (re < 0) stable.push_back(i);
  }
  if (static_cast<Eigen::Index>(stable.size()) != n) {
    return CareError(
        fmt::format("{} stable Hamiltonian eigenvalues, expected {}", stable.size(), n));
  }
  Eigen::MatrixXcd u1(n, n);
  Eigen::MatrixXcd u2(n, n);
  for (Eigen::Index c = 0; c < n; ++c) {
    const Eigen::VectorXcd v = eig.eigenvectors().col(stable[c]);
    u1.col(c) = v.head(n);
    u2.col(c) = v.tail(n);
  }
  // P = U₂ U₁⁻¹, i.e. U₁ᵀ Pᵀ = U₂ᵀ; a singular U₁ means the stable subspace is not a graph
  const Eigen::FullPivLU<Eigen::MatrixXcd> u1t_lu(u1.transpose());
  if (!u1t_lu.isInvertible()) {
    return CareError(
        "the stable subspace of the Hamiltonian has a singular upper block: (A, B) is not "
        "stabilizable");
  }
  Eigen::MatrixXd p = u1t_lu.solve(u2.transpose()).transpose().real();
  p = 0.5 * (p + p.transpose());

  // Newton-Kleinman refinement: P ← solution of (A−SP)ᵀX + X(A−SP) + Q + P S P = 0
  CareSolution out;
  double residual = CareResidual(a, s, q, p).cwiseAbs().maxCoeff();
  for (int step = 0; step < 8 && residual > 0; ++step) {
    const Eigen::MatrixXd f = a - s * p;
    if (SpectralAbscissa(f) >= 0) break;
    const Eigen::MatrixXd next = SolveLyapunov(f, q + p * s * p);
    const double next_residual = CareResidual(a, s, q, next).cwiseAbs().maxCoeff();
    if (!(next_residual < residual)) break;
    p = next;
    residual = next_residual;
    ++out.refinement_steps;
  }
  out.p = p;
  out.k = r_inv_bt * p;
  out.residual = residual;
  out.relative_residual =
      residual / std::max({1.0, q.cwiseAbs().maxCoeff(), p.cwiseAbs().maxCoeff()});
  if (!std::isfinite(residual) || out.relative_residual > 1e-6) {
    return CareError(
        fmt::format("the solution's relative residual is {:.3g}", out.relative_residual));
  }
  if (SpectralAbscissa(a - b * out.k) >= 0) {
    return CareError(
        "the solution does not stabilize A - B K: (A, B) is not stabilizable or (A, Q) not "
        "detectable");
  }
  return out;
}

}  // namespace tandem::models
