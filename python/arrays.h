#ifndef LABIAL_PYTHON_ARRAYS_H_
#define LABIAL_PYTHON_ARRAYS_H_

// numpy arrays over labial's Eigen matrices without copying: the matrix is moved to the heap and
// owned by a capsule that is the arrays' base, so the arrays keep it alive and numpy frees it with
// the last of them. Eigen matrices are column-major: a column is contiguous.

#include <utility>
#include <vector>

#include <Eigen/Core>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

namespace labial::python {

namespace py = pybind11;

// Owns `matrix` in a capsule (the base of the views below).
inline py::capsule OwnMatrix(Eigen::MatrixXd&& matrix, Eigen::MatrixXd** data) {
  auto* owned = new Eigen::MatrixXd(std::move(matrix));
  *data = owned;
  return py::capsule(owned, [](void* p) { delete static_cast<Eigen::MatrixXd*>(p); });
}

// Column `col` of `*matrix` as a 1-D array (contiguous), its base `owner`.
inline py::array_t<double> ColumnView(Eigen::MatrixXd* matrix, Eigen::Index col,
                                      const py::capsule& owner) {
  return py::array_t<double>({static_cast<py::ssize_t>(matrix->rows())},
                             {static_cast<py::ssize_t>(sizeof(double))},
                             matrix->data() + col * matrix->rows(), owner);
}

// The whole matrix as a 2-D array (frames x columns, Fortran order), its base `owner`.
inline py::array_t<double> MatrixView(Eigen::MatrixXd* matrix, const py::capsule& owner) {
  const auto rows = static_cast<py::ssize_t>(matrix->rows());
  const auto cols = static_cast<py::ssize_t>(matrix->cols());
  return py::array_t<double>(
      {rows, cols},
      {static_cast<py::ssize_t>(sizeof(double)), static_cast<py::ssize_t>(sizeof(double)) * rows},
      matrix->data(), owner);
}

// An Eigen vector as a 1-D array that owns it (moved, not copied).
inline py::array_t<double> EigenVectorArray(Eigen::VectorXd&& values) {
  auto* owned = new Eigen::VectorXd(std::move(values));
  py::capsule owner(owned, [](void* p) { delete static_cast<Eigen::VectorXd*>(p); });
  return py::array_t<double>({static_cast<py::ssize_t>(owned->size())},
                             {static_cast<py::ssize_t>(sizeof(double))}, owned->data(), owner);
}

// A std::vector's data as a 1-D array that owns it (moved, not copied).
inline py::array_t<double> VectorArray(std::vector<double>&& values) {
  auto* owned = new std::vector<double>(std::move(values));
  py::capsule owner(owned, [](void* p) { delete static_cast<std::vector<double>*>(p); });
  return py::array_t<double>({static_cast<py::ssize_t>(owned->size())},
                             {static_cast<py::ssize_t>(sizeof(double))}, owned->data(), owner);
}

}  // namespace labial::python

#endif  // LABIAL_PYTHON_ARRAYS_H_
