// Must-show: every real French alignment of ../shared/data/french/sppas (SPPAS on real speech:
// archiphonemes, fillers, pauses) synthesises without error, with finite output over the whole
// file, and LA at each bilabial below LA at the neighbouring open vowels. The reference set is
// trained in the test from a synthetic speaker (synthesis/testing/synthetic_speaker.h).
#include <cmath>
#include <filesystem>
#include <random>

#include <gtest/gtest.h>

#include "core/testing/testing.h"
#include "synthesis/synthesizer.h"
#include "synthesis/testing/synthetic_speaker.h"
#include "synthesis/trajectory_io.h"

namespace labial {
namespace {

const char* const kFiles[] = {"AC_track_0379", "AG_eac_0460",   "AP_track_0711", "BX_track_0451",
                              "EB_track_0641", "F_F_B003-P8",   "F_F_B003-P9",   "IM_track_0767",
                              "LJ_track_0431", "MB_track_0674", "MG_track_0702", "NH_track_636",
                              "SR_track_631"};

class SppasTest : public ::testing::TestWithParam<const char*> {
 protected:
  static void SetUpTestSuite() {
    inventory_ = new Inventory(Inventory::Load("fr"));
    testing::SyntheticSpeaker speaker(*inventory_);
    std::mt19937 rng(17);
    refset_ = new ReferenceSet(speaker.Train(speaker.Corpus(10, 0, &rng)));
  }
  static void TearDownTestSuite() {
    delete refset_;
    delete inventory_;
  }
  static Inventory* inventory_;
  static ReferenceSet* refset_;
};
Inventory* SppasTest::inventory_ = nullptr;
ReferenceSet* SppasTest::refset_ = nullptr;

bool IsOpenVowel(const Phoneme& p) {
  return p.is_vowel() && (p.height == Height::kOpen || p.height == Height::kNearOpen ||
                          p.height == Height::kOpenMid);
}

TEST_P(SppasTest, SynthesisesAndClosesAtBilabials) {
  const std::string relative = std::string("french/sppas/") + GetParam() + ".TextGrid";
  LABIAL_REQUIRE_SHARED_DATA(relative);
  const PhoneSequence phones =
      ReadPhonesFile(labial::testing::SharedDataDir() / relative, *inventory_, "PhonAlign");
  ASSERT_GT(phones.num_phonemes(), 10u);
  const Synthesizer synth(*refset_, *inventory_);
  const SynthesisResult r = synth.Synthesize(phones);
  const ParamTracks& t = r.tracks;
  EXPECT_DOUBLE_EQ(t.start_s, phones.phones.front().start_s);
  const double duration = phones.phones.back().end_s - phones.phones.front().start_s;
  EXPECT_EQ(t.num_frames(), static_cast<std::size_t>(std::floor(duration * 120.0 + 1e-9)) + 1);
  ASSERT_TRUE(t.values.allFinite());
  auto la_at = [&](const Phone& p) {
    const double c = 0.5 * (p.start_s + p.end_s);
    return t.values(static_cast<Eigen::Index>(std::lround((c - t.start_s) * t.rate_hz)), 0);
  };
  const std::vector<Phone>& ph = phones.phones;
  int checked = 0;
  for (std::size_t k = 0; k < ph.size(); ++k) {
    if (ph[k].pause || inventory_->Get(ph[k].symbol).place != Place::kBilabial) continue;
    const double la = la_at(ph[k]);
    // The nearest vowel on each side within the phrase (pauses stop the search).
    for (int dir : {-1, 1}) {
      for (long j = static_cast<long>(k) + dir; j >= 0 && j < static_cast<long>(ph.size());
           j += dir) {
        const Phone& q = ph[static_cast<std::size_t>(j)];
        if (q.pause) break;
        const Phoneme& phoneme = inventory_->Get(q.symbol);
        if (!phoneme.is_vowel()) continue;
        if (IsOpenVowel(phoneme)) {
          EXPECT_LT(la, la_at(q)) << GetParam() << ": /" << ph[k].symbol << "/ at " << ph[k].start_s
                                  << " s vs /" << q.symbol << "/ at " << q.start_s << " s";
          ++checked;
          if (la >= la_at(q)) {
            for (const TransitionProvenance& tr : r.transitions) {
              if (tr.param == LabialParam::kLA && tr.t_max_s > ph[k].start_s - 0.1 &&
                  tr.t_min_s < ph[k].end_s + 0.1) {
                ADD_FAILURE() << tr.key << " " << SigmoidSourceName(tr.source) << " " << tr.detail
                              << " vi " << tr.sigmoid.vi << " vf " << tr.sigmoid.vf << " c "
                              << tr.sigmoid.c << " t0 " << tr.sigmoid.t0 << " shift " << tr.shift_mm
                              << " [" << tr.t_min_s << ", " << tr.t_max_s << "]";
              }
            }
          }
        }
        break;
      }
    }
  }
  EXPECT_GT(checked, 0) << GetParam() << ": no bilabial next to an open vowel";
}

INSTANTIATE_TEST_SUITE_P(AllFiles, SppasTest, ::testing::ValuesIn(kFiles),
                         [](const ::testing::TestParamInfo<const char*>& info) {
                           std::string name = info.param;
                           for (char& c : name) {
                             if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
                           }
                           return name;
                         });

}  // namespace
}  // namespace labial
