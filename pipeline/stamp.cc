#include "pipeline/stamp.h"

#include <atomic>
#include <charconv>
#include <chrono>
#include <cstdint>

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <unistd.h>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/io/sha256.h"

namespace labial::pipeline {

Stamp ReadStamp(const std::filesystem::path& stamp_path) {
  const std::string text = ReadFile(stamp_path);
  Stamp stamp;
  try {
    const auto json = nlohmann::json::parse(text);
    stamp.fingerprint = json.at("fingerprint").get<std::string>();
    for (const auto& output : json.at("outputs"))
      stamp.outputs.emplace_back(output.get<std::string>());
    stamp.summary_json = json.value("summary", nlohmann::json::object()).dump();
  } catch (const nlohmann::json::exception& e) {
    throw DataError(stamp_path, "", std::string("not a labial stamp: ") + e.what());
  }
  return stamp;
}

bool StampIsCurrent(const std::filesystem::path& stamp_path, const std::string& fingerprint) {
  if (!std::filesystem::exists(stamp_path)) return false;
  Stamp stamp;
  try {
    stamp = ReadStamp(stamp_path);
  } catch (const DataError&) {
    return false;  // a damaged stamp means: redo
  }
  if (stamp.fingerprint != fingerprint) return false;
  for (const auto& output : stamp.outputs) {
    if (!std::filesystem::exists(stamp_path.parent_path() / output)) return false;
  }
  return true;
}

void WriteStamp(const std::filesystem::path& stamp_path, const Stamp& stamp) {
  nlohmann::json json;
  json["fingerprint"] = stamp.fingerprint;
  json["outputs"] = nlohmann::json::array();
  for (const auto& output : stamp.outputs) json["outputs"].push_back(output.generic_string());
  json["summary"] = nlohmann::json::parse(stamp.summary_json);
  WriteFileAtomically(stamp_path, json.dump(2) + "\n");
}

namespace {
std::atomic<unsigned> staging_count{0};
}  // namespace

StagingDir::StagingDir(std::filesystem::path final_dir) : final_(std::move(final_dir)) {
  staging_ = final_;
  staging_ += fmt::format(".tmp.{}.{:x}", ::getpid(), staging_count++);
  std::error_code ec;
  std::filesystem::remove_all(staging_, ec);
  std::filesystem::create_directories(staging_, ec);
  if (ec) throw DataError(staging_, "", "cannot create this folder: " + ec.message());
}

StagingDir::~StagingDir() {
  if (committed_) return;
  std::error_code ec;
  std::filesystem::remove_all(staging_, ec);
}

void StagingDir::Commit() {
  // The previous folder is moved aside (under a temporary name too), the new one renamed into
  // place, then the previous one removed: renames only, which a full disk does not stop.
  std::error_code ec;
  std::filesystem::path previous = final_;
  previous += fmt::format(".tmp.{}.old", ::getpid());
  std::filesystem::remove_all(previous, ec);
  const bool had_previous = std::filesystem::exists(final_);
  if (had_previous) {
    std::filesystem::rename(final_, previous, ec);
    if (ec) throw DataError(final_, "", "cannot move the previous folder aside: " + ec.message());
  }
  std::filesystem::rename(staging_, final_, ec);
  if (ec) {
    std::error_code ignored;
    if (had_previous) std::filesystem::rename(previous, final_, ignored);
    throw DataError(final_, "", "cannot put the new folder in place: " + ec.message());
  }
  committed_ = true;
  if (had_previous) std::filesystem::remove_all(previous, ec);
}

int ShardOfItem(std::string_view item_id, int count) {
  // FNV-1a, 64 bit: stable across platforms and runs.
  std::uint64_t hash = 14695981039346656037ull;
  for (const unsigned char c : item_id) {
    hash ^= c;
    hash *= 1099511628211ull;
  }
  return static_cast<int>(hash % static_cast<std::uint64_t>(count));
}

void ParseShard(std::string_view text, int* index, int* count) {
  const auto slash = text.find('/');
  int i = 0;
  int n = 0;
  const auto parse = [](std::string_view part, int* value) {
    const auto [end, ec] = std::from_chars(part.data(), part.data() + part.size(), *value);
    return ec == std::errc() && end == part.data() + part.size();
  };
  if (slash == std::string_view::npos || !parse(text.substr(0, slash), &i) ||
      !parse(text.substr(slash + 1), &n) || n < 1 || i < 1 || i > n) {
    throw UsageError(fmt::format("--shard '{}': expected I/N with 1 <= I <= N, e.g. 2/8", text));
  }
  *index = i - 1;
  *count = n;
}

}  // namespace labial::pipeline
