// labial.smooth: the GCV smoothing spline (core/numerics/smoothing_spline.h), called as
// scipy.interpolate.make_smoothing_spline is.
#include <optional>
#include <string>
#include <utility>

#include <fmt/format.h>
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include "core/error.h"
#include "core/numerics/smoothing_spline.h"
#include "python/arrays.h"
#include "python/bindings.h"

namespace labial::python {
namespace {

using InArray = py::array_t<double, py::array::c_style | py::array::forcecast>;

// SmoothingSpline::Fit takes Eigen vectors: the one copy of the input.
Eigen::VectorXd ToVector(const InArray& a, const char* name) {
  if (a.ndim() != 1) {
    throw py::value_error(fmt::format("smooth: {} must be 1-D, got {} dimensions", name, a.ndim()));
  }
  return Eigen::Map<const Eigen::VectorXd>(a.data(), a.shape(0));
}

struct PySpline {
  SmoothingSpline spline;
  SmoothingSplineSummary summary;
};

py::tuple Smooth(const InArray& x, const InArray& y, const std::optional<InArray>& w,
                 std::optional<double> lam, int degree) {
  const Eigen::VectorXd xv = ToVector(x, "x");
  const Eigen::VectorXd yv = ToVector(y, "y");
  const Eigen::VectorXd wv = w ? ToVector(*w, "w") : Eigen::VectorXd();
  if (yv.size() != xv.size() || (wv.size() != 0 && wv.size() != xv.size())) {
    throw py::value_error("smooth: x, y (and w) must have the same length");
  }
  SmoothingSplineOptions options;
  options.degree = degree;
  if (lam) {
    if (!(*lam >= 0.0)) throw py::value_error("smooth: lam must be >= 0 (None: chosen by GCV)");
    options.lam = *lam;
  }
  if (!options.Check()) throw UsageError("smooth: degree must be 3 or 5");
  PySpline out;
  {
    py::gil_scoped_release release;
    out.spline = SmoothingSpline::Fit(xv, yv, wv, options, &out.summary);
  }
  const double used = out.spline.lam();
  return py::make_tuple(std::move(out), used);
}

py::array Evaluate(const PySpline& s, const InArray& x, int nu) {
  if (nu < 0 || nu > s.spline.degree()) {
    throw py::value_error(fmt::format("nu must be 0..{}", s.spline.degree()));
  }
  const Eigen::VectorXd xv = Eigen::Map<const Eigen::VectorXd>(x.data(), x.size());
  Eigen::VectorXd values;
  {
    py::gil_scoped_release release;
    values = s.spline.Evaluate(xv, nu);
  }
  py::array_t<double> out = EigenVectorArray(std::move(values));
  std::vector<py::ssize_t> shape(x.shape(), x.shape() + x.ndim());
  return out.reshape(shape);
}

py::dict Summary(const PySpline& s) {
  const SmoothingSplineSummary& m = s.summary;
  py::dict d;
  d["num_samples"] = m.num_samples;
  d["num_used"] = m.num_used;
  d["lam"] = m.lam;
  d["lam_from_gcv"] = m.lam_from_gcv;
  d["gcv_interpolates"] = m.gcv_interpolates;
  d["gcv"] = m.gcv;
  d["effective_dof"] = m.effective_dof;
  d["residual_rms"] = m.residual_rms;
  d["gcv_evaluations"] = m.gcv_evaluations;
  d["report"] = m.BriefReport();
  return d;
}

}  // namespace

void BindNumerics(py::module_& m) {
  py::class_<PySpline>(m, "SmoothingSpline",
                       "A fitted smoothing spline; call it as scipy's BSpline: spline(x, nu=0).")
      .def("__call__", &Evaluate, py::arg("x"), py::arg("nu") = 0,
           "Values (nu = 0) or derivative of order nu at x (any shape).")
      .def_property_readonly("lam", [](const PySpline& s) { return s.spline.lam(); })
      .def_property_readonly("degree", [](const PySpline& s) { return s.spline.degree(); })
      .def_property_readonly(
          "knots",
          [](const PySpline& s) { return VectorArray(std::vector<double>(s.spline.knots())); })
      .def_property_readonly("summary", &Summary);
  m.def("smooth", &Smooth, py::arg("x"), py::arg("y"), py::arg("w") = py::none(),
        py::arg("lam") = py::none(), py::arg("degree") = 3,
        R"doc(smooth(x, y, w=None, lam=None, degree=3) -> (spline, lam)

The smoothing spline of scipy.interpolate.make_smoothing_spline(x, y, w, lam) (degree 3; 5
penalises the third derivative): minimises sum w (y - f(x))^2 + lam * integral f''^2, lam
chosen by generalised cross-validation when None. NaN values of y are gaps the spline bridges.
Returns the spline (callable: spline(t)) and the lam used. Raises labial.DataError naming the
sample for x not strictly increasing.)doc");
}

}  // namespace labial::python
