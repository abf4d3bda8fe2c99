#ifndef LABIAL_CORE_DATA_DIR_H_
#define LABIAL_CORE_DATA_DIR_H_

#include <filesystem>

namespace labial {

// The folder of labial's own data files (phoneme inventories, symbol maps, speakers, sentences):
// $LABIAL_DATA_DIR when set, else <prefix>/share/labial beside the installed program, else the
// source tree's data/ folder. Throws DataError when none exists.
std::filesystem::path DataDir();

// DataDir() / relative, checked to exist.
std::filesystem::path DataFile(const std::filesystem::path& relative);

// The project's version, "0.1.0".
const char* Version();

}  // namespace labial

#endif  // LABIAL_CORE_DATA_DIR_H_
