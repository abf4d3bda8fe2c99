#include "core/phonetics/symbol_map.h"

#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/error.h"
#include "core/phonetics/inventory.h"

namespace labial {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;

std::vector<std::string> Targets(const SymbolMap& map, const std::string& label) {
  const SymbolTarget* t = map.Find(label);
  return t == nullptr ? std::vector<std::string>{"<none>"} : t->symbols;
}

TEST(SymbolMap, SppasArchiphonemesAndFillers) {
  const SymbolMap sppas = SymbolMap::Builtin("sppas", "fr");
  EXPECT_THAT(Targets(sppas, "A/"), ElementsAre("a"));
  EXPECT_THAT(Targets(sppas, "O/"), ElementsAre("O"));
  EXPECT_THAT(Targets(sppas, "U~/"), ElementsAre("e~"));
  EXPECT_THAT(Targets(sppas, "O~"), ElementsAre("o~"));
  for (const char* filler : {"fp", "#", "+", "euh", "sil", "_", "dummy"}) {
    ASSERT_NE(sppas.Find(filler), nullptr) << filler;
    EXPECT_TRUE(sppas.Find(filler)->is_pause()) << filler;
  }
}

TEST(SymbolMap, IpaXsampaEspeakArpabetAndGermanSampa) {
  EXPECT_THAT(Targets(SymbolMap::Builtin("ipa", "fr"), "ɔ̃"), ElementsAre("o~"));
  EXPECT_THAT(Targets(SymbolMap::Builtin("ipa", "fr"), "ˈɛː"), ElementsAre("E"));  // marks ignored
  EXPECT_THAT(Targets(SymbolMap::Builtin("ipa", "fr"), "ɥ"), ElementsAre("H"));
  EXPECT_THAT(Targets(SymbolMap::Builtin("xsampa", "fr"), "E~"), ElementsAre("e~"));
  EXPECT_THAT(Targets(SymbolMap::Builtin("espeak", "fr"), "W~"), ElementsAre("9~"));
  EXPECT_THAT(Targets(SymbolMap::Builtin("espeak", "fr"), "dZ"), ElementsAre("d", "Z"));
  EXPECT_THAT(Targets(SymbolMap::Builtin("espeak", "fr"), "n^"), ElementsAre("J"));
  EXPECT_THAT(Targets(SymbolMap::Builtin("arpabet", "en"), "AH0"), ElementsAre("AH"));
  EXPECT_THAT(Targets(SymbolMap::Builtin("arpabet", "en"), "er1"), ElementsAre("ER"));
  EXPECT_TRUE(SymbolMap::Builtin("arpabet", "en").Find("sp")->is_pause());
  EXPECT_TRUE(SymbolMap::Builtin("sampa", "de").Find("&p:")->is_pause());
  EXPECT_THAT(Targets(SymbolMap::Builtin("sampa", "de"), "aI"), ElementsAre("aI"));
  EXPECT_THAT(Targets(SymbolMap::Builtin("ipa", "de"), "ɐ"), ElementsAre("6"));
}

TEST(SymbolMap, UserFileFormat) {
  const SymbolMap map =
      SymbolMap::Parse("% comment\n\naa\ta\n#  _\nTS   t S\n@ignore '\n", "user.tsv");
  EXPECT_THAT(Targets(map, "aa"), ElementsAre("a"));
  EXPECT_THAT(Targets(map, "'aa"), ElementsAre("a"));
  EXPECT_TRUE(map.Find("#")->is_pause());
  EXPECT_THAT(Targets(map, "TS"), ElementsAre("t", "S"));
  EXPECT_EQ(map.Find("bb"), nullptr);
}

TEST(SymbolMap, DroppedLabels) {
  const SymbolMap map = SymbolMap::Parse("a a\n@drop ; en:h\n", "drop.tsv");
  EXPECT_TRUE(map.Drops(";"));
  EXPECT_TRUE(map.Drops(" en:h "));
  EXPECT_FALSE(map.Drops("a"));
  EXPECT_EQ(map.Find(";"), nullptr);  // not a phone: readers that do not drop see no entry
  EXPECT_THROW(SymbolMap::Parse("@drop\n", "d.tsv"), DataError);
  EXPECT_THROW(SymbolMap::Parse("a a\n@drop a\n", "d.tsv"), DataError);
  EXPECT_THROW(SymbolMap::Parse("@drop a\na a\n", "d.tsv"), DataError);
  // The built-in espeak maps drop espeak-ng's linking glide; French also English h.
  for (const char* language : {"fr", "en", "de"}) {
    EXPECT_TRUE(SymbolMap::Builtin("espeak", language).Drops(";")) << language;
  }
  EXPECT_TRUE(SymbolMap::Builtin("espeak", "fr").Drops("en:h"));
  EXPECT_THAT(Targets(SymbolMap::Builtin("espeak", "fr"), "en:eI"), ElementsAre("e"));
  EXPECT_THAT(Targets(SymbolMap::Builtin("espeak", "en"), "en-us:A@"), ElementsAre("AA", "R"));
}

TEST(SymbolMap, MalformedUserFileNamesTheLine) {
  try {
    SymbolMap::Parse("aa\ta\nbb\n", "user.tsv");
    FAIL();
  } catch (const DataError& e) {
    EXPECT_THAT(e.what(), HasSubstr("user.tsv: line 2:"));
    EXPECT_THAT(e.what(), HasSubstr("expected 'LABEL TARGET"));
  }
  EXPECT_THROW(SymbolMap::Parse("aa a\naa e\n", "dup.tsv"), DataError);
  EXPECT_THROW(SymbolMap::Parse("@strip 1\n", "dir.tsv"), DataError);
}

TEST(SymbolMap, UserMapOverridesBuiltins) {
  SymbolMap map = SymbolMap::AllBuiltin("fr");
  EXPECT_THAT(Targets(map, "O/"), ElementsAre("O"));
  map.MergeOverriding(SymbolMap::Parse("O/ o\n", "mine.tsv"));
  EXPECT_THAT(Targets(map, "O/"), ElementsAre("o"));
}

TEST(SymbolMap, UserTargetOutsideTheInventoryIsRejected) {
  const Inventory fr = Inventory::Load("fr");
  EXPECT_THROW(fr.CheckMap(SymbolMap::Parse("x QQ\n", "bad.tsv"), "bad.tsv"), DataError);
}

}  // namespace
}  // namespace labial
