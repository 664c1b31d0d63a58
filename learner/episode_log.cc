#include "learner/episode_log.h"

#include <algorithm>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <fmt/format.h>

#include "common/checkpoint_file.h"
#include "common/error.h"

namespace skysep::learner {
namespace {

std::vector<std::string> Cells(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream row(line);
  std::string cell;
  while (std::getline(row, cell, ',')) out.push_back(cell);
  return out;
}

}  // namespace

std::vector<sim::EpisodeMetrics> TruncateEpisodeLog(const std::string& path, int64_t episodes,
                                                    int episode_steps, const std::string& want) {
  std::vector<sim::EpisodeMetrics> history;
  const std::string how_to_go_on = "restore it (its header and first " + std::to_string(episodes) +
                                   " rows) from a copy, or train a new run with another --run-id";
  if (!std::filesystem::exists(path)) {
    if (episodes == 0) return history;
    throw Error(ErrorCode::kNotFound,
                fmt::format("'{}' is missing, but the checkpoint was written after {} episodes: {}",
                            path, episodes, how_to_go_on));
  }
  std::ifstream in(path);
  std::string header;
  if (!std::getline(in, header) || header.empty()) {
    if (episodes == 0) return history;
    throw Error(ErrorCode::kCorrupt, fmt::format("'{}' has no header: {}", path, how_to_go_on));
  }
  if (!want.empty() && header != want) {
    throw Error(ErrorCode::kInvalidArgument,
                fmt::format("'{}' has the columns '{}', this skysep writes '{}' (the run was "
                            "started by an older skysep): resume it with that version, or train "
                            "a new run with another --run-id",
                            path, header, want));
  }
  const std::vector<std::string> names = Cells(header);
  const auto column = [&](const char* name) {
    const auto it = std::find(names.begin(), names.end(), name);
    if (it == names.end()) {
      throw Error(ErrorCode::kCorrupt,
                  "'" + path + "': no column '" + name + "' in the header '" + header + "'");
    }
    return static_cast<size_t>(it - names.begin());
  };
  const size_t episode = column("episode"), reward = column("reward"),
               intrusions = column("intrusions"), drift = column("drift_deg");
  const size_t needed = std::max({episode, reward, intrusions, drift});
  std::string kept = header + "\n", line;
  int64_t line_no = 1;
  while (static_cast<int64_t>(history.size()) < episodes && std::getline(in, line)) {
    ++line_no;
    const std::vector<std::string> v = Cells(line);
    if (v.size() <= needed) {
      // A row cut short by a crash mid-write is repaired (dropped) only as the last line.
      if (in.peek() == std::char_traits<char>::eof()) break;
      throw Error(ErrorCode::kCorrupt,
                  fmt::format("'{}' line {}: a row cut short ('{}') before other rows: {}", path,
                              line_no, line, how_to_go_on));
    }
    const int64_t want = static_cast<int64_t>(history.size()) + 1;
    if (std::atoll(v[episode].c_str()) != want) {
      throw Error(ErrorCode::kCorrupt,
                  fmt::format("'{}' line {}: episode {} where episode {} belongs: the log has a "
                              "gap; {}",
                              path, line_no, v[episode], want, how_to_go_on));
    }
    kept += line + "\n";
    history.push_back({std::atof(v[reward].c_str()),
                       std::atof(v[intrusions].c_str()),
                       std::atof(v[drift].c_str()),
                       episode_steps,
                       {}});
  }
  in.close();
  if (static_cast<int64_t>(history.size()) < episodes) {
    throw Error(ErrorCode::kCorrupt,
                fmt::format("'{}' has {} complete episode rows, but the checkpoint was written "
                            "after {} episodes: {}",
                            path, history.size(), episodes, how_to_go_on));
  }
  WriteFileAtomic(path, kept);
  return history;
}

void AppendRunEvent(const std::string& run_dir, const RunEvent& e) {
  const std::string path = run_dir + "/" + kEventLogFile;
  const bool fresh = !std::filesystem::exists(path) || std::filesystem::file_size(path) == 0;
  const std::time_t now = std::time(nullptr);
  char utc[32];
  std::strftime(utc, sizeof(utc), "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&now));
  std::string detail = e.detail;
  std::replace(detail.begin(), detail.end(), '\n', ' ');
  std::replace(detail.begin(), detail.end(), ',', ';');
  std::string row = fmt::format("{},{},{},{}\n", e.episode, e.event, utc, detail);
  if (fresh) row = "episode,event,utc,detail\n" + row;
  CreateRegularFile(path, false);
  std::ofstream out(path, std::ios::app);
  out << row;
  out.flush();
  if (!out) throw Error(ErrorCode::kIo, "cannot append to '" + path + "'");
}

std::vector<RunEvent> ReadRunEvents(const std::string& run_dir) {
  std::vector<RunEvent> events;
  std::ifstream in(run_dir + "/" + kEventLogFile);
  std::string line;
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    std::string episode, event, utc, detail;
    if (!std::getline(ss, episode, ',') || !std::getline(ss, event, ',') ||
        !std::getline(ss, utc, ','))
      continue;
    std::getline(ss, detail);
    char* end = nullptr;
    const long long v = std::strtoll(episode.c_str(), &end, 10);
    if (episode.empty() || *end != '\0' || v < 0 || event.empty())
      continue;  // the header, a torn row
    events.push_back({v, event, detail});
  }
  return events;
}

}  // namespace skysep::learner
