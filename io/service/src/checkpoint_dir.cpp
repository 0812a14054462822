// The service's checkpoint folder (checkpoint_dir.h).
#include "ehlc/io/service/checkpoint_dir.h"

#include <algorithm>
#include <cstdio>
#include <exception>
#include <regex>
#include <stdexcept>
#include <system_error>
#include <utility>

#include "ehlc/io/files/checkpoint.h"

namespace ehlc::io::service {
namespace {

const std::regex& checkpoint_name() {
  static const std::regex name(R"(checkpoint-([0-9]{6,})\.ehlc)");
  return name;
}

// The number of a checkpoint's file name, or none for another file.
std::optional<std::uint64_t> number_of(const std::filesystem::path& p) {
  std::smatch m;
  const std::string name = p.filename().string();
  if (!std::regex_match(name, m, checkpoint_name())) return std::nullopt;
  return std::stoull(m[1].str());
}

// The plant part of an identity ("... plant HASH"), and what is before it.
std::pair<std::string, std::string> split_identity(const std::string& id) {
  const std::size_t at = id.rfind(" plant ");
  if (at == std::string::npos) return {id, ""};
  return {id.substr(0, at), id.substr(at + 7)};
}

}  // namespace

std::string checkpoint_identity(const std::string& run, std::uint64_t parameter_hash) {
  char hex[17];
  (void)std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(parameter_hash));
  return run + " plant " + hex;
}

CheckpointDir::CheckpointDir(std::filesystem::path dir, std::size_t keep) : dir_(std::move(dir)), keep_(keep) {
  std::error_code ec;
  std::filesystem::create_directories(dir_, ec);
  if (ec || !std::filesystem::is_directory(dir_)) {
    throw std::runtime_error("state directory " + dir_.string() + ": cannot create it" +
                             (ec ? ": " + ec.message() : std::string(" (not a directory)")));
  }
  if (keep_ == 0) throw std::invalid_argument("--keep-checkpoints: at least 1");
}

std::vector<std::filesystem::path> CheckpointDir::list() const {
  std::vector<std::pair<std::uint64_t, std::filesystem::path>> found;
  for (const std::filesystem::directory_entry& e : std::filesystem::directory_iterator(dir_)) {
    if (const std::optional<std::uint64_t> n = number_of(e.path()); n && e.is_regular_file()) {
      found.emplace_back(*n, e.path());
    }
  }
  std::sort(found.begin(), found.end());
  std::vector<std::filesystem::path> paths;
  paths.reserve(found.size());
  for (auto& f : found) paths.push_back(std::move(f.second));
  return paths;
}

std::optional<Resumed> CheckpointDir::usable(const std::filesystem::path& path, const std::string& identity,
                                             const fuzzy::RuleBase& expected, const control::CompensationLaw& law,
                                             bool any_plant, std::ostream& out) const {
  const auto [run, plant] = split_identity(identity);
  const auto refuse = [&](const std::string& why) {
    out << "resume    refused " << path.string() << ": " << why << "\n";
    return std::nullopt;
  };
  try {
    ResumedModel r = load_checkpoint(path);
    if (!r.info) return refuse(r.note.empty() ? "no sidecar (" + path.filename().string() + ".json)" : r.note);
    const auto [their_run, their_plant] = split_identity(r.info->run);
    if (their_run != run) return refuse("saved by '" + their_run + "', this service runs '" + run + "'");
    if (their_plant != plant) {
      if (!any_plant) {
        return refuse("learnt under plant parameters " + their_plant + ", this plant's are " + plant +
                      " (--any-plant loads it)");
      }
      out << "resume    " << path.string() << " was learnt under plant parameters " << their_plant
          << ", this plant's are " << plant << ": loaded (--any-plant)\n";
    }
    check_resumed_model(r.model, expected, law, path);
    out << "resume    " << describe_resume(r, path) << "\n";
    return Resumed{path, std::move(r.model), r.info->total_version};
  } catch (const std::exception& e) {
    return refuse(e.what());
  }
}

std::optional<Resumed> CheckpointDir::newest_usable(const std::string& identity, const fuzzy::RuleBase& expected,
                                                    const control::CompensationLaw& law, bool any_plant,
                                                    std::ostream& out) const {
  const std::vector<std::filesystem::path> all = list();
  for (auto it = all.rbegin(); it != all.rend(); ++it) {
    if (std::optional<Resumed> r = usable(*it, identity, expected, law, any_plant, out)) return r;
  }
  return std::nullopt;
}

std::optional<Resumed> CheckpointDir::numbered(std::uint64_t n, const std::string& identity,
                                               const fuzzy::RuleBase& expected, const control::CompensationLaw& law,
                                               bool any_plant, std::ostream& out) const {
  const std::filesystem::path path = path_of(n);
  if (!std::filesystem::exists(path)) {
    out << "resume    refused checkpoint " << n << ": no " << path.string() << " (the newest " << keep_
        << " are kept)\n";
    return std::nullopt;
  }
  return usable(path, identity, expected, law, any_plant, out);
}

std::filesystem::path CheckpointDir::path_of(std::uint64_t n) const {
  char name[40];
  (void)std::snprintf(name, sizeof name, "checkpoint-%06llu.ehlc", static_cast<unsigned long long>(n));
  return dir_ / name;
}

std::filesystem::path CheckpointDir::next_path() const {
  const std::vector<std::filesystem::path> all = list();
  return path_of(all.empty() ? 1 : *number_of(all.back()) + 1);
}

void CheckpointDir::prune(std::ostream& out) const {
  const std::vector<std::filesystem::path> all = list();
  if (all.size() <= keep_) return;
  for (std::size_t i = 0; i + keep_ < all.size(); ++i) {
    std::error_code ec;
    std::filesystem::path side = all[i];
    side += ".json";
    std::filesystem::remove(all[i], ec);
    std::filesystem::remove(side, ec);
    out << "checkpoint removed " << all[i].string() << " (the newest " << keep_ << " kept)"
        << (ec ? ": " + ec.message() : std::string()) << "\n";
  }
}

}  // namespace ehlc::io::service
