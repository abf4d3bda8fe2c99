// End-to-end test of `labial evaluate` as a user runs it: a simulated corpus (`labial simulate
// --no-render`), its reference set (`labial train`), then the evaluation of the test split with
// the baseline and the ablation; and its usage and data errors. Skipped when labial is not built.
#include <cstdio>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "core/atomic_file.h"
#include "core/testing/testing.h"

namespace labial {
namespace {

std::string Labial() { return "'" + testing::LabialProgram().string() + "'"; }
std::string Q(const std::filesystem::path& p) { return "'" + p.string() + "'"; }

class EvaluateCommandTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    if (!std::filesystem::exists(testing::LabialProgram())) return;
    dir_ = new testing::TempDir;
    std::string out;
    const std::filesystem::path corpus = dir_->path() / "corpus";
    ASSERT_EQ(
        testing::RunCommand(
            Labial() + " simulate --preset demo --seed 3 --no-render --out " + Q(corpus), &out),
        0)
        << out;
    ASSERT_EQ(testing::RunCommand(Labial() + " train " + Q(corpus / "manifest.yaml") +
                                      " --recorded-params --out " + Q(dir_->path() / "spk.h5"),
                                  &out),
              0)
        << out;
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  static std::filesystem::path Manifest() { return dir_->path() / "corpus" / "manifest.yaml"; }
  static std::filesystem::path Refset() { return dir_->path() / "spk.h5"; }
  static testing::TempDir* dir_;
};
testing::TempDir* EvaluateCommandTest::dir_ = nullptr;

TEST_F(EvaluateCommandTest, WritesSummaryPlotsAndPageWithTheSideBySideTable) {
  LABIAL_REQUIRE_PROGRAM();
  const std::filesystem::path out_dir = dir_->path() / "eval";
  std::string out;
  ASSERT_EQ(
      testing::RunCommand(Labial() + " evaluate --refset " + Q(Refset()) + " --manifest " +
                              Q(Manifest()) + " --split test --recorded-params --out " + Q(out_dir),
                          &out),
      0)
      << out;
  // The table on stdout: labial, the baseline, the ablation and the paper's figures.
  EXPECT_NE(out.find("| labial (paper) |"), std::string::npos) << out;
  EXPECT_NE(out.find("| auto ("), std::string::npos) << out;
  EXPECT_NE(out.find("(window)"), std::string::npos) << out;
  EXPECT_NE(out.find("closed frames held"), std::string::npos) << out;
  EXPECT_NE(out.find("Cohen & Massaro"), std::string::npos) << out;
  EXPECT_NE(out.find("without amplitude adaptation"), std::string::npos) << out;
  EXPECT_NE(out.find("| 11.66 | 0.67 |"), std::string::npos) << out;

  const nlohmann::json j = nlohmann::json::parse(ReadFile(out_dir / "summary.json"));
  ASSERT_TRUE(j["overall"]["rmse_percent"].is_number()) << j.dump(1);
  EXPECT_GT(j["overall"]["rmse_percent"].get<double>(), 0.0);
  EXPECT_LT(j["overall"]["rmse_percent"].get<double>(), 30.0);
  EXPECT_GT(j["overall"]["r"].get<double>(), 0.3);
  for (const char* p : {"LA", "PR", "ST", "JA"}) {
    ASSERT_TRUE(j["parameters"][p]["rmse_percent"].is_number()) << p;
    ASSERT_TRUE(j["parameters"][p]["r"].is_number()) << p;
  }
  // Every test item of the manifest, with its own figures and its plot.
  const std::string manifest = ReadFile(Manifest());
  std::size_t test_items = 0;
  for (std::size_t at = manifest.find("split: test"); at != std::string::npos;
       at = manifest.find("split: test", at + 1)) {
    ++test_items;
  }
  ASSERT_GT(test_items, 0u);
  ASSERT_EQ(j["items"].size(), test_items);
  const std::string html = ReadFile(out_dir / "index.html");
  for (const auto& item : j["items"]) {
    const std::string id = item["id"];
    EXPECT_TRUE(item["overall"]["rmse_percent"].is_number()) << id;
    EXPECT_TRUE(item["baseline"]["overall"]["r"].is_number()) << id;
    EXPECT_TRUE(std::filesystem::exists(out_dir / item["plot"].get<std::string>())) << id;
    EXPECT_NE(html.find("id=\"" + id + "\""), std::string::npos) << id;
  }
  EXPECT_NE(html.find("data:image/png;base64,"), std::string::npos);
  // auto, labial, dominance, window, ablation, paper; the dominance model is the set's own.
  EXPECT_EQ(j["comparison"].size(), 6u);
  EXPECT_TRUE(j["baseline_from_reference_set"].get<bool>());
  EXPECT_TRUE(j["bilabial_closure"]["labial"]["fraction"].is_number());
  EXPECT_TRUE(j["closed_frames_held"]["window"]["fraction"].is_number());
  EXPECT_TRUE(std::filesystem::exists(out_dir / "table.csv"));
}

// `labial synth --model`: each of the set's models and auto; an unknown model is a usage error.
TEST_F(EvaluateCommandTest, SynthWithEachModel) {
  LABIAL_REQUIRE_PROGRAM();
  std::string out;
  std::string previous;
  for (const char* model : {"paper", "dominance", "window", "auto"}) {
    const std::filesystem::path traj = dir_->path() / (std::string("traj_") + model + ".csv");
    ASSERT_EQ(
        testing::RunCommand(Labial() + " synth --refset " + Q(Refset()) +
                                " --text 'Le petit papa' --model " + model + " --out " + Q(traj),
                            &out),
        0)
        << out;
    EXPECT_NE(out.find("models: LA "), std::string::npos) << out;
    const std::string csv = ReadFile(traj);
    EXPECT_GT(csv.size(), 100u) << model;
    if (std::string(model) != "auto") {
      EXPECT_NE(csv, previous) << model;
    }
    previous = csv;
  }
  EXPECT_EQ(
      testing::RunCommand(Labial() + " synth --refset " + Q(Refset()) +
                              " --text 'papa' --model neural --out " + Q(dir_->path() / "x.csv"),
                          &out),
      2)
      << out;
}

// The test split is never seen by training: with every test item's track file replaced by
// garbage, `labial train` writes the same reference set, the choices of auto included, bit for
// bit but for its creation time and the manifest's hash.
TEST_F(EvaluateCommandTest, GarbageTestTracksTrainTheSameReferenceSet) {
  LABIAL_REQUIRE_PROGRAM();
  std::string out;
  if (testing::RunCommand("/usr/bin/python3 -c 'import h5py, yaml'", &out) != 0) {
    GTEST_SKIP() << "h5py and PyYAML are needed to compare the sets";
  }
  const std::filesystem::path copy = dir_->path() / "garbage_corpus";
  std::filesystem::copy(dir_->path() / "corpus", copy, std::filesystem::copy_options::recursive);
  // Garbage that the manifest still accepts (it checks each file's SHA-256 and that it is a track
  // file): every number of every test item's track file replaced by noise, the manifest's hash of
  // the file updated.
  const std::string garble =
      "import yaml,sys,os,hashlib,h5py,numpy as np\n"
      "path=sys.argv[1]; d=os.path.dirname(path); text=open(path).read()\n"
      "rng=np.random.default_rng(7); n=0\n"
      "def noise(name,obj):\n"
      "  if isinstance(obj,h5py.Dataset) and obj.dtype.kind=='f':\n"
      "    obj[...]=rng.uniform(-1e3,1e3,obj.shape)\n"
      "for it in yaml.safe_load(text)['items']:\n"
      "  if it.get('split')!='test': continue\n"
      "  f=os.path.join(d,it['recording']['tracks']['file'])\n"
      "  old=hashlib.sha256(open(f,'rb').read()).hexdigest()\n"
      "  with h5py.File(f,'r+') as h: h.visititems(noise)\n"
      "  new=hashlib.sha256(open(f,'rb').read()).hexdigest()\n"
      "  assert new!=old; text=text.replace(old,new); n+=1\n"
      "open(path,'w').write(text); print(n)\n";
  WriteFileAtomically(dir_->path() / "garble.py", garble);
  ASSERT_EQ(testing::RunCommand("/usr/bin/python3 " + Q(dir_->path() / "garble.py") + " " +
                                    Q(copy / "manifest.yaml"),
                                &out),
            0)
      << out;
  ASSERT_GT(std::stoi(out), 0) << out;
  const std::filesystem::path garbage_set = dir_->path() / "garbage.h5";
  ASSERT_EQ(testing::RunCommand(Labial() + " train " + Q(copy / "manifest.yaml") +
                                    " --recorded-params --out " + Q(garbage_set),
                                &out),
            0)
      << out;
  // Every attribute and every dataset, bit for bit; created_utc and manifest_sha256 aside.
  const std::string compare =
      "import h5py,sys,numpy as np\n"
      "a=h5py.File(sys.argv[1],'r'); b=h5py.File(sys.argv[2],'r')\n"
      "def names(f):\n"
      "  out=['/']; f.visit(out.append); return out\n"
      "assert names(a)==names(b), 'different objects'\n"
      "n=0\n"
      "for k in names(a):\n"
      "  x=a[k]; y=b[k]\n"
      "  assert sorted(x.attrs)==sorted(y.attrs), k\n"
      "  for at in x.attrs:\n"
      "    if at in ('created_utc','manifest_sha256'): continue\n"
      "    u=np.asarray(x.attrs[at]); v=np.asarray(y.attrs[at])\n"
      "    assert u.tobytes()==v.tobytes() if u.dtype.kind!='O' else list(u.flat)==list(v.flat), "
      "(k,at)\n"
      "  if isinstance(x,h5py.Dataset):\n"
      "    u=x[...]; v=y[...]\n"
      "    assert (u.tobytes()==v.tobytes()) if u.dtype.kind!='O' else list(u.flat)==list(v.flat), "
      "k\n"
      "    n+=1\n"
      "print('same', n)\n";
  WriteFileAtomically(dir_->path() / "compare.py", compare);
  ASSERT_EQ(testing::RunCommand("/usr/bin/python3 " + Q(dir_->path() / "compare.py") + " " +
                                    Q(Refset()) + " " + Q(garbage_set),
                                &out),
            0)
      << out;
  EXPECT_NE(out.find("same"), std::string::npos) << out;
}

TEST_F(EvaluateCommandTest, BadUsageAndBadDataFail) {
  LABIAL_REQUIRE_PROGRAM();
  std::string out;
  EXPECT_EQ(testing::RunCommand(Labial() + " evaluate --refset " + Q(Refset()) + " --manifest " +
                                    Q(Manifest()) + " --split dev --out " + Q(dir_->path() / "x"),
                                &out),
            2)
      << out;
  EXPECT_EQ(testing::RunCommand(Labial() + " evaluate --refset " + Q(Refset()) + " --manifest " +
                                    Q(Manifest()) + " --tolerance 0 --out " + Q(dir_->path() / "x"),
                                &out),
            2)
      << out;
  // A reference set that is not one: exit 1, the file named.
  const std::filesystem::path bogus = dir_->path() / "bogus.h5";
  WriteFileAtomically(bogus, "not an HDF5 file\n");
  EXPECT_EQ(testing::RunCommand(Labial() + " evaluate --refset " + Q(bogus) + " --manifest " +
                                    Q(Manifest()) + " --out " + Q(dir_->path() / "x"),
                                &out),
            1)
      << out;
  EXPECT_NE(out.find("bogus.h5"), std::string::npos) << out;
  EXPECT_FALSE(std::filesystem::exists(dir_->path() / "x" / "summary.json"));
}

}  // namespace
}  // namespace labial
