#include "sim/linalg.h"
#include <Eigen/Dense>

using Matrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

extern "C" int linalg_eigenvalues(int n, const double *a, double *re, double *im)
{
    Eigen::Map<const Matrix> m(a, n, n);
    Eigen::EigenSolver<Matrix> solver(m, false);
    if (solver.info() != Eigen::Success) return -1;
    for (int i = 0; i < n; i++) {
        re[i] = solver.eigenvalues()[i].real();
        im[i] = solver.eigenvalues()[i].imag();
    }
    return 0;
}

extern "C" int linalg_solve(int m, int n, const double *a, const double *b, double *x)
{
    Eigen::Map<const Matrix> am(a, m, n);
    Eigen::Map<const Eigen::VectorXd> bm(b, m);
    Eigen::ColPivHouseholderQR<Matrix> qr(am);
    if (qr.rank() < n) return -1;
    Eigen::Map<Eigen::VectorXd>(x, n) = qr.solve(bm);
    return 0;
}
