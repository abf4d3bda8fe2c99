// Accuracy matrix: speaker model x synthesis model. For every speaker model (ta, ohman,
// gestural), anticipation strategy and seed, the `labial` program as a user runs it:
//
//   labial simulate --preset paper --no-render --speaker S --model M --strategy A --seed N
//                   [--closure-mm C] --out W/corpus
//   labial train W/corpus/manifest.yaml --out W/speaker.h5
//   labial evaluate --refset W/speaker.h5 --manifest W/corpus/manifest.yaml --split test
//                   --no-plots --out W/eval
//
// and the table `labial evaluate` prints, every synthesis model it reports (labial, the
// ablation, Cohen & Massaro, and whatever others it gains), read by its header, gathered into
// one Markdown matrix: RMSE % of range, r, RMSE % per parameter, bilabials within 1 mm (and any
// further column the table has). Then, per run, labial's RMSE against the best other model's,
// and one RESULT line per speaker model for scripts/bench.sh (goal of issue #15: labial at most
// 1.15x the best other model on every speaker model, r >= 0.95).
//
//   accuracy_bench [--models ta,ohman,gestural] [--strategies look_ahead,time_locked]
//                  [--seeds 1,2] [--closures speaker|0|10,...] [--work DIR] [--out FILE.md]
//                  [--labial PATH] [--reuse] [--train-args ARGS]
//
// Speakers: ta is spk_lookahead (look-ahead) and spk_timelocked (time-locked), the shipped ta
// speakers; ohman is spk_ohman and gestural spk_gestural, with --strategy for the time-locked
// runs. --closures: the lip markers' distance at closure (`speaker`: the speaker file's). The
// work folder (default: a temporary one, removed) keeps every run's corpus, reference set,
// evaluation and the programs' outputs; with --reuse, a run whose `labial evaluate` output is
// already there is read again instead of run (to rebuild the matrix). --train-args: further
// arguments of every `labial train` (e.g. "--lip-contact"), split at spaces by the shell.
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <sys/wait.h>
#include <unistd.h>

#include "bench/bench_clock.h"
#include "core/atomic_file.h"

namespace {

namespace fs = std::filesystem;

struct Options {
  std::vector<std::string> models = {"ta", "ohman", "gestural"};
  std::vector<std::string> strategies = {"look_ahead", "time_locked"};
  std::vector<std::string> seeds = {"1", "2"};
  std::vector<std::string> closures = {"speaker"};
  fs::path work;
  fs::path out;
  std::string labial = LABIAL_PROGRAM;
  bool reuse = false;      // a run whose evaluate.log is in the work folder is read, not run again
  std::string train_args;  // further arguments of `labial train` (e.g. --lip-contact)
};

std::vector<std::string> SplitList(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream in(s);
  std::string item;
  while (std::getline(in, item, ',')) {
    if (!item.empty()) out.push_back(item);
  }
  return out;
}

std::string Trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t");
  const auto e = s.find_last_not_of(" \t\r\n");
  return b == std::string::npos ? std::string() : s.substr(b, e - b + 1);
}

std::string Quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

// Runs a shell command, its output (stdout and stderr) into `log`; false on a non-zero status.
bool Run(const std::string& command, const fs::path& log, std::string* output) {
  const std::string full = command + " >" + Quote(log.string()) + " 2>&1";
  const int status = std::system(full.c_str());
  *output = labial::ReadFile(log);
  return status == 0;
}

// One row of `labial evaluate`'s table.
struct ModelRow {
  std::string model;
  std::map<std::string, std::string> cells;  // by header
};

// The rows of the Markdown table whose header starts with "| model |", the paper's row left out.
std::vector<ModelRow> ParseTable(const std::string& text, std::vector<std::string>* header) {
  std::vector<ModelRow> rows;
  std::stringstream in(text);
  std::string line;
  bool in_table = false;
  auto cells_of = [](const std::string& l) {
    std::vector<std::string> cells;
    std::stringstream ls(l.substr(1));
    std::string cell;
    while (std::getline(ls, cell, '|')) cells.push_back(Trim(cell));
    if (!cells.empty() && cells.back().empty()) cells.pop_back();
    return cells;
  };
  while (std::getline(in, line)) {
    line = Trim(line);
    if (line.rfind("| model |", 0) == 0) {
      *header = cells_of(line);
      in_table = true;
      continue;
    }
    if (!in_table) continue;
    if (line.empty() || line[0] != '|') {
      in_table = false;
      continue;
    }
    const std::vector<std::string> cells = cells_of(line);
    if (cells.empty() || cells[0].rfind("---", 0) == 0 || cells[0].rfind("paper (", 0) == 0)
      continue;
    ModelRow row;
    row.model = cells[0];
    for (std::size_t i = 1; i < cells.size() && i < header->size(); ++i) {
      row.cells[(*header)[i]] = cells[i];
    }
    rows.push_back(row);
  }
  return rows;
}

struct RunKey {
  std::string model, strategy, closure, seed;
  std::string Name() const {
    return fmt::format("{}_{}_{}_s{}", model, strategy, closure == "speaker" ? "spk" : closure,
                       seed);
  }
};

struct RunResult {
  RunKey key;
  bool ok = false;
  std::string error;
  std::vector<ModelRow> rows;
  double wall_s = 0.0;
};

std::string SpeakerFile(const RunKey& k) {
  if (k.model == "ta") return k.strategy == "time_locked" ? "spk_timelocked" : "spk_lookahead";
  return "spk_" + k.model;
}

RunResult RunOne(const Options& o, const RunKey& k) {
  RunResult r;
  r.key = k;
  const labial::bench::Timer timer;
  const fs::path dir = o.work / k.Name();
  fs::create_directories(dir);
  const std::string corpus = (dir / "corpus").string();
  const std::string manifest = (dir / "corpus" / "manifest.yaml").string();
  const std::string refset = (dir / "speaker.h5").string();
  std::string sim = fmt::format(
      "{} simulate --preset paper --no-render --speaker {} --model {} --strategy {} --seed {} "
      "--out {}",
      Quote(o.labial), SpeakerFile(k), k.model, k.strategy, k.seed, Quote(corpus));
  if (k.closure != "speaker") sim += " --closure-mm " + k.closure;
  const std::vector<std::pair<std::string, std::string>> steps = {
      {"simulate", sim},
      {"train", fmt::format("{} train {} --out {}{}", Quote(o.labial), Quote(manifest),
                            Quote(refset), o.train_args.empty() ? "" : " " + o.train_args)},
      {"evaluate", fmt::format("{} evaluate --refset {} --manifest {} --split test --no-plots "
                               "--out {}",
                               Quote(o.labial), Quote(refset), Quote(manifest),
                               Quote((dir / "eval").string()))}};
  std::string output;
  std::vector<std::string> header;
  if (o.reuse && fs::exists(dir / "evaluate.log")) {
    r.rows = ParseTable(labial::ReadFile(dir / "evaluate.log"), &header);
    r.ok = !r.rows.empty();
    if (r.ok) return r;
  }
  for (const auto& [name, command] : steps) {
    std::fprintf(stderr, "[%s] %s\n", k.Name().c_str(), command.c_str());
    if (!Run(command, dir / (name + ".log"), &output)) {
      r.error = fmt::format("`labial {}` failed (see {})", name, (dir / (name + ".log")).string());
      return r;
    }
  }
  r.rows = ParseTable(output, &header);
  r.ok = !r.rows.empty();
  if (!r.ok) r.error = "no table in `labial evaluate`'s output";
  r.wall_s = timer.Wall();
  return r;
}

double Number(const std::string& cell) {
  char* end = nullptr;
  const double v = std::strtod(cell.c_str(), &end);
  return end == cell.c_str() ? std::nan("") : v;
}

// The matrix: one row per run and synthesis model.
std::string Matrix(const std::vector<RunResult>& results) {
  static const std::vector<std::pair<std::string, std::string>> kColumns = {
      {"overall RMSE %", "RMSE %"},
      {"overall r", "r"},
      {"LA RMSE %", "LA"},
      {"PR RMSE %", "PR"},
      {"ST RMSE %", "ST"},
      {"JA RMSE %", "JA"},
      {"bilabials within 1 mm", "bilabials within 1 mm"}};
  // Further columns the evaluation may gain (not the per-parameter r), in order of appearance.
  std::vector<std::string> extra;
  for (const RunResult& r : results) {
    for (const ModelRow& row : r.rows) {
      for (const auto& [name, value] : row.cells) {
        bool known = name.size() > 2 && name.substr(name.size() - 2) == " r";
        for (const auto& c : kColumns) known = known || c.first == name;
        bool seen = false;
        for (const auto& e : extra) seen = seen || e == name;
        if (!known && !seen) extra.push_back(name);
      }
    }
  }
  std::string t = "| speaker model | strategy | closure | seed | synthesis model |";
  std::string rule = "| --- | --- | --- | --- | --- |";
  for (const auto& c : kColumns) {
    t += " " + c.second + " |";
    rule += " --- |";
  }
  for (const auto& e : extra) {
    t += " " + e + " |";
    rule += " --- |";
  }
  t += "\n" + rule + "\n";
  for (const RunResult& r : results) {
    const std::string closure = r.key.closure == "speaker" ? "file" : r.key.closure + " mm";
    const std::string prefix =
        fmt::format("| {} | {} | {} | {} |", r.key.model, r.key.strategy, closure, r.key.seed);
    if (!r.ok) {
      t += prefix + " (failed: " + r.error + ") |\n";
      continue;
    }
    for (const ModelRow& row : r.rows) {
      t += prefix + " " + row.model + " |";
      for (const auto& c : kColumns) {
        const auto it = row.cells.find(c.first);
        t += " " + (it == row.cells.end() ? std::string("-") : it->second) + " |";
      }
      for (const auto& e : extra) {
        const auto it = row.cells.find(e);
        t += " " + (it == row.cells.end() ? std::string("-") : it->second) + " |";
      }
      t += "\n";
    }
  }
  t += "| paper (Robert et al. 2007, 30 sentences) | | | | | 11.66 | 0.67 | | | | | - |\n";
  return t;
}

struct Ratio {
  double labial = 0, best = 0, ratio = 0, labial_r = 0;  // labial's RMSE and r, the best other's
  std::string best_model;
  double auto_rmse = 0, best_single = 0, auto_ratio = 0;  // auto against the best single model
};

// The rows `labial evaluate` prints: "labial (paper)" (or "labial" before the three models), its
// ablation "labial without amplitude adaptation", "auto (...)", and the other models by name.
bool IsPaper(const std::string& model) { return model == "labial" || model == "labial (paper)"; }
bool IsAblation(const std::string& model) { return model.rfind("labial without", 0) == 0; }
bool IsAuto(const std::string& model) { return model.rfind("auto", 0) == 0; }

// The paper's model against the best of the other models (its ablation and auto, which may be the
// paper's model itself, are not others), and auto against the best single model.
Ratio LabialAgainstBest(const RunResult& r) {
  Ratio out;
  out.best = out.best_single = 1e9;
  for (const ModelRow& row : r.rows) {
    const double rmse = Number(row.cells.at("overall RMSE %"));
    if (IsAuto(row.model)) {
      out.auto_rmse = rmse;
      continue;
    }
    if (IsAblation(row.model)) continue;
    out.best_single = std::min(out.best_single, rmse);
    if (IsPaper(row.model)) {
      out.labial = rmse;
      out.labial_r = Number(row.cells.at("overall r"));
    } else if (rmse < out.best) {
      out.best = rmse;
      out.best_model = row.model;
    }
  }
  out.ratio = out.labial / out.best;
  out.auto_ratio = out.auto_rmse > 0 ? out.auto_rmse / out.best_single : 0.0;
  return out;
}

Options ParseOptions(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "%s needs a value\n", a.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--models") {
      o.models = SplitList(value());
    } else if (a == "--strategies") {
      o.strategies = SplitList(value());
    } else if (a == "--seeds") {
      o.seeds = SplitList(value());
    } else if (a == "--closures") {
      o.closures = SplitList(value());
    } else if (a == "--work") {
      o.work = value();
    } else if (a == "--out") {
      o.out = value();
    } else if (a == "--labial") {
      o.labial = value();
    } else if (a == "--reuse") {
      o.reuse = true;
    } else if (a == "--train-args") {
      o.train_args = value();
    } else {
      std::fprintf(stderr,
                   "usage: accuracy_bench [--models ta,ohman,gestural] [--strategies "
                   "look_ahead,time_locked] [--seeds 1,2] [--closures speaker,0,10] [--work DIR] "
                   "[--out FILE.md] [--labial PATH] [--reuse] [--train-args ARGS]\n");
      std::exit(2);
    }
  }
  return o;
}

}  // namespace

int main(int argc, char** argv) {
  Options o = ParseOptions(argc, argv);
  const bool temporary = o.work.empty();
  if (temporary) o.work = fs::temp_directory_path() / fmt::format("labial-accuracy-{}", getpid());
  fs::create_directories(o.work);
  const labial::bench::Timer timer;

  std::vector<RunResult> results;
  for (const std::string& model : o.models) {
    for (const std::string& strategy : o.strategies) {
      for (const std::string& closure : o.closures) {
        for (const std::string& seed : o.seeds) {
          results.push_back(RunOne(o, {model, strategy, closure, seed}));
          const RunResult& r = results.back();
          std::fprintf(stderr, "[%s] %s (%.0f s)\n", r.key.Name().c_str(),
                       r.ok ? "done" : r.error.c_str(), r.wall_s);
        }
      }
    }
  }

  std::string report =
      "Accuracy matrix: speaker model x synthesis model, `labial evaluate "
      "--split test` on the paper preset (RMSE % of range; parameter columns "
      "RMSE %)\n\n" +
      Matrix(results) + "\n";
  report +=
      "| speaker model | strategy | closure | seed | labial RMSE % | labial r | best other "
      "| its RMSE % | labial / best |\n| --- | --- | --- | --- | --- | --- | --- | --- | --- "
      "|\n";
  std::map<std::string, Ratio> worst;       // per speaker model: the run of the largest ratio
  std::map<std::string, Ratio> worst_auto;  // per speaker model: auto's largest ratio
  std::map<std::string, double> lowest_r;   // and labial's lowest r over its runs
  bool all_ok = true;
  for (const RunResult& r : results) {
    if (!r.ok) {
      all_ok = false;
      continue;
    }
    const Ratio q = LabialAgainstBest(r);
    report += fmt::format("| {} | {} | {} | {} | {:.2f} | {:.3f} | {} | {:.2f} | {:.2f}x |\n",
                          r.key.model, r.key.strategy,
                          r.key.closure == "speaker" ? "file" : r.key.closure + " mm", r.key.seed,
                          q.labial, q.labial_r, q.best_model, q.best, q.ratio);
    Ratio& w = worst[r.key.model];
    if (q.ratio > w.ratio) w = q;
    Ratio& wa = worst_auto[r.key.model];
    if (q.auto_ratio > wa.auto_ratio) wa = q;
    const auto it = lowest_r.find(r.key.model);
    if (it == lowest_r.end() || q.labial_r < it->second) lowest_r[r.key.model] = q.labial_r;
  }
  std::printf("%s\n(%zu runs, %.0f s wall)\n", report.c_str(), results.size(), timer.Wall());
  if (!o.out.empty()) labial::WriteFileAtomically(o.out, report);
  for (const std::string& model : o.models) {
    const auto it = worst.find(model);
    if (it == worst.end()) continue;
    const Ratio& w = it->second;
    const double r_min = lowest_r.at(model);
    const bool met = w.ratio <= 1.15 && r_min >= 0.95;
    std::printf(
        "RESULT|accuracy on %s speakers, labial against the best other model (worst run; "
        "RMSE %%)|%.2f %% (r >= %.3f)|%s %.2f %%|%.2fx|<= 1.15x, r >= 0.95|%s\n",
        model.c_str(), w.labial, r_min, w.best_model.c_str(), w.best, w.ratio,
        met ? "met" : "MISSED");
    const auto a = worst_auto.find(model);
    if (a == worst_auto.end() || a->second.auto_rmse <= 0) continue;
    std::printf(
        "RESULT|accuracy on %s speakers, auto against the best single model (worst run; RMSE "
        "%%)|%.2f %%|%.2f %%|%.3fx|<= 1x|%s\n",
        model.c_str(), a->second.auto_rmse, a->second.best_single, a->second.auto_ratio,
        a->second.auto_ratio <= 1.0 + 1e-9 ? "met" : "MISSED");
  }
  if (temporary) fs::remove_all(o.work);
  return all_ok ? 0 : 1;
}
