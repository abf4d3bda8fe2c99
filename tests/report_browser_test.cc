// The main job's report (DIR/report/index.html) rendered in headless Chromium: every image loads
// (naturalWidth > 0), the lip animation's video decodes (its first frame is available), and the
// summaries are HTML tables stating the job's real time.
#include <regex>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/atomic_file.h"
#include "core/testing/testing.h"
#include "tests/end_to_end.h"

namespace labial::e2e {
namespace {

using ::testing::HasSubstr;

// Appended to a copy of the report: once the page and its media have loaded, writes what it found
// into <pre id="labial-check">. The image with id "labial-control" is broken on purpose, to show
// that a broken image is seen as one.
constexpr const char* kCheckScript = R"html(
<img id="labial-control" src="data:image/png;base64,iVBORw0KGgoAAAAA" alt="control">
<pre id="labial-check">pending</pre>
<script>
window.addEventListener('load', function () {
  var images = Array.prototype.filter.call(document.images, function (img) {
    return img.id !== 'labial-control';
  });
  var broken = images.filter(function (img) { return !(img.complete && img.naturalWidth > 0); });
  var control = document.getElementById('labial-control');
  var videos = Array.prototype.slice.call(document.getElementsByTagName('video'));
  var states = [];
  // The tables (by their first header cell), Markdown or text summaries left in <pre>, and the
  // run's time as the summary table states it.
  var tables = Array.prototype.slice.call(document.getElementsByTagName('table'));
  var heads = tables.map(function (t) { return t.rows[0].cells[0].textContent || 'blank'; });
  var markdown = Array.prototype.filter.call(document.getElementsByTagName('pre'), function (p) {
    return p.textContent.indexOf('|---') >= 0 || p.textContent.indexOf('Training:') >= 0 ||
        p.textContent.indexOf('time:') >= 0;
  }).length;
  var total = 'none';
  tables.forEach(function (t) {
    Array.prototype.forEach.call(t.rows, function (r) {
      if (r.cells[0].textContent === 'total before this report') total = r.cells[2].textContent;
    });
  });
  function report() {
    document.getElementById('labial-check').textContent =
        'tables=' + heads.join(',').replace(/ /g, '_') + ' markdown=' + markdown +
        ' total=' + total.replace(/ /g, '_') + ' ' +
        'images=' + images.length + ' broken=' + broken.length +
        ' control_broken=' + (control.naturalWidth === 0) +
        ' videos=' + videos.length + ' ' + states.join(' ') + ' done';
  }
  var pending = videos.length;
  if (pending === 0) { report(); return; }
  videos.forEach(function (video) {
    function settle(state) { states.push(state); if (--pending === 0) report(); }
    if (video.readyState >= 2) {
      settle('video=' + video.videoWidth + 'x' + video.videoHeight);
      return;
    }
    video.addEventListener('loadeddata', function () {
      settle('video=' + video.videoWidth + 'x' + video.videoHeight);
    });
    video.addEventListener('error', function () {
      settle('video_error=' + (video.error ? video.error.code : '?'));
    });
    video.load();
  });
});
</script>
)html";

std::string Chromium() {
  for (const char* name : {"/usr/bin/chromium", "/usr/bin/chromium-browser"}) {
    if (fs::exists(name)) return name;
  }
  return "";
}

TEST(ReportInBrowser, EveryImageLoadsAndTheVideoDecodes) {
  LABIAL_REQUIRE_PROGRAM();
  const std::string chromium = Chromium();
  if (chromium.empty()) GTEST_SKIP() << "chromium is not installed (scripts/packages.txt)";
  testing::TempDir dir;
  SimulateTracksCorpus(dir / "corpus");
  const Result run = Labial("run " + Quote(dir / "corpus/manifest.yaml") + " --out " +
                            Quote(dir / "run") + " --threads 2");
  ASSERT_EQ(run.code, 0) << run.output;
  const fs::path report = dir / "run/report/index.html";
  ASSERT_TRUE(fs::exists(report));

  std::string html = ReadFile(report);
  const std::size_t body_end = html.rfind("</body>");
  ASSERT_NE(body_end, std::string::npos);
  html.insert(body_end, kCheckScript);
  const fs::path page = dir / "check.html";
  WriteFileAtomically(page, html);

  std::string out;
  const int code = testing::RunCommand(
      "timeout 120 " + Quote(chromium) +
          " --headless --no-sandbox --disable-gpu --disable-quic --no-first-run"
          " --disable-background-networking --disable-component-update --disable-sync"
          " --disable-dev-shm-usage --mute-audio --user-data-dir=" +
          Quote(dir / "chromium-profile") + " --virtual-time-budget=30000 --dump-dom " +
          Quote("file://" + page.string()) + " 2>/dev/null",
      &out);
  ASSERT_EQ(code, 0) << out.substr(0, 2000);
  std::smatch check;
  ASSERT_TRUE(std::regex_search(out, check, std::regex("<pre id=\"labial-check\">([^<]*)</pre>")))
      << out.substr(0, 2000);
  const std::string result = check[1].str();
  SCOPED_TRACE(result);
  ASSERT_THAT(result, HasSubstr(" done"));
  EXPECT_THAT(result, HasSubstr(" broken=0 "));
  EXPECT_THAT(result, HasSubstr(" control_broken=true "));
  std::smatch images;
  ASSERT_TRUE(std::regex_search(result, images, std::regex("images=([0-9]+)")));
  // The parameter plots, the sigmoids and the evaluation's plot of the test sentence at least.
  EXPECT_GE(std::stoi(images[1].str()), 5);
  // The measured and predicted lips of a test sentence, and its text spoken with the lips.
  EXPECT_THAT(result, HasSubstr(" videos=2 "));
  // The speech animation carries the sound: a Vorbis track beside the VP8 one (Matroska codec
  // ids of its track entries).
  const std::string speech = ReadFile(dir / "run/report/figures/speech_s003.webm");
  EXPECT_NE(speech.find("A_VORBIS"), std::string::npos);
  EXPECT_NE(speech.find("V_VP8"), std::string::npos);
  // The run summary, the training summary and the evaluation are HTML tables, none pasted text.
  EXPECT_THAT(result, HasSubstr(" markdown=0 "));
  EXPECT_TRUE(std::regex_search(result, std::regex("tables=stage,.*parameter,.*model")));
  std::smatch total;
  ASSERT_TRUE(std::regex_search(result, total, std::regex(" total=([0-9.]+)_s ")));
  EXPECT_GT(std::stod(total[1].str()), 0.0);  // the job's real time, not "0.0 s"
  EXPECT_TRUE(std::regex_search(
      result, std::regex("video=[1-9][0-9]*x[1-9][0-9]*.*video=[1-9][0-9]*x[1-9][0-9]*")));
}

}  // namespace
}  // namespace labial::e2e
