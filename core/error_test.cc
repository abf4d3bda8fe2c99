#include "core/error.h"

#include <gtest/gtest.h>

namespace labial {
namespace {

TEST(DataError, NamesFilePlaceAndMessage) {
  const DataError error("ann/a.TextGrid", LinePlace(14), "expected 'xmax = <number>'");
  EXPECT_STREQ(error.what(), "ann/a.TextGrid: line 14: expected 'xmax = <number>'");
  EXPECT_EQ(error.place(), "line 14");
  EXPECT_EQ(error.file(), "ann/a.TextGrid");
}

TEST(DataError, OmitsAnEmptyPlace) {
  EXPECT_STREQ(DataError("x.h5", "", "not an HDF5 file").what(), "x.h5: not an HDF5 file");
  EXPECT_STREQ(DataError("no file here").what(), "no file here");
}

}  // namespace
}  // namespace labial
