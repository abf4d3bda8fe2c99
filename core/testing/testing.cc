#include "core/testing/testing.h"

#include <unistd.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <sstream>

namespace labial::testing {

TempDir::TempDir() {
  std::random_device device;
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::ostringstream name;
  name << "labial_test_";
  if (info != nullptr) name << info->test_suite_name() << "_" << info->name() << "_";
  name << ::getpid() << "_" << std::hex << device();
  std::string clean = name.str();
  for (char& c : clean) {
    if (c == '/') c = '_';
  }
  path_ = std::filesystem::temp_directory_path() / clean;
  std::filesystem::create_directories(path_);
}

TempDir::~TempDir() {
  if (std::getenv("LABIAL_KEEP_TEST_DIRS") != nullptr) return;
  std::error_code ec;
  std::filesystem::remove_all(path_, ec);
}

std::filesystem::path SharedDataDir() {
  const std::filesystem::path dir = LABIAL_SHARED_DATA_DIR;
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec)) return {};
  return std::filesystem::canonical(dir, ec);
}

std::filesystem::path SourceDir() { return LABIAL_SOURCE_DIR; }

std::filesystem::path LabialProgram() { return LABIAL_PROGRAM; }

int RunCommand(const std::string& command, std::string* output) {
  const std::string full = command + " 2>&1";
  FILE* pipe = ::popen(full.c_str(), "r");
  if (pipe == nullptr) return -1;
  std::array<char, 4096> buffer{};
  std::string captured;
  std::size_t n = 0;
  while ((n = std::fread(buffer.data(), 1, buffer.size(), pipe)) > 0) captured.append(buffer.data(), n);
  const int status = ::pclose(pipe);
  if (output != nullptr) *output = captured;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

}  // namespace labial::testing
