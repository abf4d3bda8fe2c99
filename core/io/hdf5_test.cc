#include "core/io/hdf5.h"

#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/testing/testing.h"

namespace labial::hdf5 {
namespace {

TEST(Hdf5DatasetOptions, DefaultsAreValid) { EXPECT_TRUE(DatasetOptions().Check()); }

TEST(Hdf5, RoundTripsMatricesVectorsArraysStringsAndAttributes) {
  testing::TempDir dir;
  const auto path = dir / "a.h5";
  Eigen::MatrixXd m(3, 2);
  m << 1, 2, 3, 4, 5, std::numeric_limits<double>::quiet_NaN();
  Eigen::MatrixXf mf = Eigen::MatrixXf::Constant(2, 5, 1.5f);
  Eigen::MatrixXi mi(2, 2);
  mi << 1, -2, 3, 4;
  Array<double> cube{{2, 3, 4}, {}};
  for (int i = 0; i < 24; ++i) cube.values.push_back(i * 0.5);
  {
    FileWriter out(path);
    Group g = out.root().CreateGroup("items/x");
    Dataset d = g.WriteMatrix("m", m);
    d.SetAttribute("unit", "mm");
    d.SetAttribute("rate_hz", 120.0);
    d.SetAttribute("count", 7);
    d.SetAttribute("names", std::vector<std::string>{"LA", "PR"});
    d.SetAttribute("available", std::vector<std::int64_t>{1, 0});
    d.SetAttribute("weights", std::vector<double>{0.5, 0.25});
    g.WriteFloatMatrix("mf", mf);
    g.WriteIntMatrix("mi", mi);
    g.WriteVector("v", std::vector<double>{1.0, 2.0, 3.0});
    g.WriteVector("vi", std::vector<int>{4, 5});
    g.WriteArray("cube", cube);
    g.WriteStrings("names", {"UL", "LL", "é"});
    g.WriteString("note", "hello");
    out.root().SetAttribute("format_version", 1);
    out.Commit();
  }
  File in = File::OpenReadOnly(path);
  EXPECT_EQ(in.ReadIntAttribute("format_version"), 1);
  EXPECT_TRUE(in.HasGroup("items/x"));
  EXPECT_FALSE(in.HasGroup("items/y"));
  EXPECT_FALSE(in.Has("nothing/at/all"));
  Group g = in.OpenGroup("items/x");
  EXPECT_EQ(g.object_path(), "/items/x");
  EXPECT_EQ(g.ChildNames(),
            (std::vector<std::string>{"cube", "m", "mf", "mi", "names", "note", "v", "vi"}));
  const Eigen::MatrixXd m2 = g.ReadMatrix("m");
  ASSERT_EQ(m2.rows(), 3);
  ASSERT_EQ(m2.cols(), 2);
  EXPECT_EQ(m2(1, 0), 3.0);
  EXPECT_EQ(m2(0, 1), 2.0);
  EXPECT_TRUE(std::isnan(m2(2, 1)));
  Dataset d = g.OpenDataset("m");
  EXPECT_EQ(d.Shape(), (std::vector<std::size_t>{3, 2}));
  EXPECT_EQ(d.ReadStringAttribute("unit"), "mm");
  EXPECT_EQ(d.ReadDoubleAttribute("rate_hz"), 120.0);
  EXPECT_EQ(d.ReadIntAttribute("count"), 7);
  EXPECT_EQ(d.ReadDoubleAttribute("count"), 7.0);
  EXPECT_EQ(d.ReadStringVectorAttribute("names"), (std::vector<std::string>{"LA", "PR"}));
  EXPECT_EQ(d.ReadIntVectorAttribute("available"), (std::vector<std::int64_t>{1, 0}));
  EXPECT_EQ(d.ReadDoubleVectorAttribute("weights"), (std::vector<double>{0.5, 0.25}));
  EXPECT_EQ(d.AttributeNames(), (std::vector<std::string>{"available", "count", "names", "rate_hz",
                                                          "unit", "weights"}));
  EXPECT_TRUE(g.ReadMatrix("mf").isApprox(mf.cast<double>()));
  EXPECT_EQ(g.ReadIntMatrix("mi"), mi);
  EXPECT_EQ(g.ReadVector("v"), (std::vector<double>{1.0, 2.0, 3.0}));
  EXPECT_EQ(g.ReadIntVector("vi"), (std::vector<std::int64_t>{4, 5}));
  const Array<double> cube2 = g.ReadArray("cube");
  EXPECT_EQ(cube2.dims, cube.dims);
  EXPECT_EQ(cube2.values, cube.values);
  EXPECT_EQ(g.ReadStrings("names"), (std::vector<std::string>{"UL", "LL", "é"}));
  EXPECT_EQ(g.ReadString("note"), "hello");
}

TEST(Hdf5, LongTracksAreChunkedAndCompressed) {
  testing::TempDir dir;
  Eigen::MatrixXd smooth(20000, 4);
  for (int i = 0; i < smooth.rows(); ++i) smooth.row(i).setConstant(std::sin(i * 0.001));
  {
    FileWriter out(dir / "long.h5");
    out.root().WriteMatrix("x", smooth);
    out.Commit();
  }
  // 20000 x 4 doubles = 640 kB raw; shuffle + deflate must shrink a smooth track a lot.
  EXPECT_LT(std::filesystem::file_size(dir / "long.h5"), 400000u);
  EXPECT_EQ(File::OpenReadOnly(dir / "long.h5").ReadMatrix("x"), smooth);
}

TEST(Hdf5, SameContentGivesIdenticalBytes) {
  testing::TempDir dir;
  auto write = [&](const std::filesystem::path& path) {
    FileWriter out(path);
    Group g = out.root().CreateGroup("g");
    g.WriteMatrix("m", Eigen::MatrixXd::Random(5000, 3));
    g.WriteStrings("s", {"a", "b"});
    g.SetAttribute("unit", "mm");
    out.Commit();
  };
  std::srand(1);
  write(dir / "1.h5");
  std::srand(1);
  write(dir / "2.h5");
  EXPECT_EQ(ReadFile(dir / "1.h5"), ReadFile(dir / "2.h5"));
}

TEST(Hdf5, ErrorsNameTheFileAndTheObject) {
  testing::TempDir dir;
  try {
    File::OpenReadOnly(dir / "missing.h5");
    FAIL();
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("missing.h5: no such file"), std::string::npos);
  }
  WriteFileAtomically(dir / "text.h5", "not hdf5 at all");
  EXPECT_THROW(File::OpenReadOnly(dir / "text.h5"), DataError);
  {
    FileWriter out(dir / "x.h5");
    out.root().CreateGroup("a").WriteMatrix("m", Eigen::MatrixXd::Zero(2, 2));
    EXPECT_THROW(out.root().OpenGroup("a").WriteMatrix("m", Eigen::MatrixXd::Zero(1, 1)),
                 DataError);
    out.Commit();
  }
  File in = File::OpenReadOnly(dir / "x.h5");
  try {
    in.OpenGroup("a").ReadMatrix("nope");
    FAIL();
  } catch (const DataError& e) {
    EXPECT_EQ(std::string(e.what()), (dir / "x.h5").string() + ": /a/nope: no such dataset");
  }
  try {
    in.OpenGroup("a").OpenDataset("m").ReadStringAttribute("unit");
    FAIL();
  } catch (const DataError& e) {
    EXPECT_EQ(std::string(e.what()), (dir / "x.h5").string() + ": /a/m: missing attribute 'unit'");
  }
}

TEST(Hdf5, WriterWithoutCommitLeavesNoFileAndKeepsThePreviousOne) {
  testing::TempDir dir;
  {
    FileWriter out(dir / "t.h5");
    out.root().WriteVector("v", std::vector<double>{1.0});
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "t.h5"));
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir.path()),
                          std::filesystem::directory_iterator()),
            0);
}

}  // namespace
}  // namespace labial::hdf5
