// Linear-quadratic regulation: the continuous-time algebraic Riccati equation (CARE) and the
// LQR gain, solved in our own code with Eigen.
//
//   Aᵀ P + P A − P B R⁻¹ Bᵀ P + Q = 0,   K = R⁻¹ Bᵀ P,   u = −K s minimizes ∫ sᵀQs + uᵀRu dt.
//
// Method: the stable invariant subspace of the Hamiltonian matrix
//   H = [A  −B R⁻¹ Bᵀ; −Q  −Aᵀ]
// (eigenvector method: P = U₂ U₁⁻¹ from the n eigenvectors whose eigenvalues have negative real
// part), then Newton-Kleinman refinement steps (each a Lyapunov solve) until the residual stops
// falling. Meant for the small systems of reduced models (n up to about 10).
#pragma once

#include <Eigen/Core>

#include "tandem/core/error.h"

namespace tandem::models {

struct CareSolution {
  Eigen::MatrixXd p;             // P (n x n), symmetric positive semi-definite, stabilizing
  Eigen::MatrixXd k;             // K = R⁻¹ Bᵀ P (m x n)
  double residual = 0;           // max |Aᵀ P + P A − P B R⁻¹ Bᵀ P + Q| over the entries
  double relative_residual = 0;  // residual / max(1, max |Q|, max |P|)
  int refinement_steps = 0;      // Newton-Kleinman steps taken after the eigenvector solution
};

// Solves the CARE for A (n x n), B (n x m), Q (n x n, symmetric PSD), R (m x m, symmetric PD).
// Fails (an Error naming which condition) if the sizes disagree, R is not positive definite,
// the Hamiltonian has eigenvalues on the imaginary axis ((A, B) not stabilizable or (A, Q) not
// detectable), or the result does not stabilize A − B K.
Result<CareSolution> SolveCare(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b,
                               const Eigen::MatrixXd& q, const Eigen::MatrixXd& r);

// Solves the Lyapunov equation Fᵀ X + X F + C = 0 for X (n x n) by vectorization
// ((I ⊗ Fᵀ + Fᵀ ⊗ I) vec X = −vec C). F must be Hurwitz for a unique solution.
Eigen::MatrixXd SolveLyapunov(const Eigen::MatrixXd& f, const Eigen::MatrixXd& c);

// Largest real part among the eigenvalues of a square matrix (< 0: Hurwitz, stable).
double SpectralAbscissa(const Eigen::MatrixXd& m);

}  // namespace tandem::models
