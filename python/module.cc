// The `labial` Python module: the library's API, numpy arrays in and out (python/bindings.h).
// Errors: DataError -> labial.DataError (a ValueError: "FILE: PLACE: MESSAGE", with .file,
// .place and .message), UsageError -> labial.UsageError (a ValueError); unknown keywords are
// TypeErrors. Long calls release the GIL; the log goes to logging.getLogger("labial").
#include <cstdlib>
#include <exception>
#include <filesystem>

#include <dlfcn.h>
#include <pybind11/pybind11.h>

#include "core/data_dir.h"
#include "core/error.h"
#include "python/bindings.h"
#include "python/logging_bridge.h"

namespace labial::python {
namespace {

// An installed module (PREFIX/lib/python3/dist-packages/labial.so) finds its data in
// PREFIX/share/labial, as the installed program does; the build tree's uses the source tree's.
void PointAtInstalledData() {
  if (const char* env = std::getenv("LABIAL_DATA_DIR"); env != nullptr && *env != '\0') return;
  Dl_info info;
  if (dladdr(reinterpret_cast<void*>(&PointAtInstalledData), &info) == 0 ||
      info.dli_fname == nullptr) {
    return;
  }
  std::error_code ec;
  const std::filesystem::path so = std::filesystem::canonical(info.dli_fname, ec);
  if (ec) return;
  const std::filesystem::path data =
      so.parent_path().parent_path().parent_path().parent_path() / "share" / "labial";
  if (std::filesystem::is_directory(data / "phonetics", ec)) {
    setenv("LABIAL_DATA_DIR", data.c_str(), 0);
  }
}

void BindErrors(py::module_& m) {
  // Never freed: the types live as long as the interpreter (a static's destructor would run after
  // it is finalised).
  static auto* data_error = new py::exception<DataError>(m, "DataError", PyExc_ValueError);
  static auto* usage_error = new py::exception<UsageError>(m, "UsageError", PyExc_ValueError);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const DataError& e) {
      const py::handle type = *data_error;
      py::object error = type(e.what());
      error.attr("file") = e.file().string();
      error.attr("place") = e.place();
      error.attr("message") = e.message();
      PyErr_SetObject(type.ptr(), error.ptr());
    } catch (const UsageError& e) {
      (*usage_error)(e.what());
    }
  });
}

}  // namespace
}  // namespace labial::python

PYBIND11_MODULE(labial, m) {
  using namespace labial::python;
  m.doc() =
      "labial: lip and jaw trajectories from timed phonemes and a speaker's reference set "
      "(Robert, Laprie & Bonneau 2007), the library behind the `labial` command line.";
  m.attr("__version__") = labial::Version();
  // numpy at import, not inside the first call that returns an array (a tenth of a second).
  py::module_::import("numpy");
  PointAtInstalledData();
  BindErrors(m);
  InstallLoggingBridge(m);
  BindPhonetics(m);
  BindReferenceSet(m);
  BindSynthesis(m);
  BindNumerics(m);
  BindTracks(m);
  BindJobs(m);
}
