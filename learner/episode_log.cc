#include "learner/episode_log.h"

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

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
                                                    int episode_steps) {
  std::vector<sim::EpisodeMetrics> history;
  if (!std::filesystem::exists(path)) return history;
  std::ifstream in(path);
  std::string header;
  if (!std::getline(in, header)) return history;
  const std::vector<std::string> names = Cells(header);
  const auto column = [&](const char* name) {
    const auto it = std::find(names.begin(), names.end(), name);
    if (it == names.end()) {
      throw Error(ErrorCode::kCorrupt,
                  "'" + path + "': no column '" + name + "' in the header '" + header + "'");
    }
    return static_cast<size_t>(it - names.begin());
  };
  const size_t reward = column("reward"), intrusions = column("intrusions"),
               drift = column("drift_deg");
  const size_t needed = std::max({reward, intrusions, drift});
  std::string kept = header + "\n", line;
  while (static_cast<int64_t>(history.size()) < episodes && std::getline(in, line)) {
    const std::vector<std::string> v = Cells(line);
    if (v.size() <= needed) continue;  // a row cut short by a crash mid-write
    kept += line + "\n";
    history.push_back({std::atof(v[reward].c_str()), std::atof(v[intrusions].c_str()),
                       std::atof(v[drift].c_str()), episode_steps, {}});
  }
  in.close();
  std::ofstream out(path, std::ios::trunc);
  out << kept;
  if (!out) throw Error(ErrorCode::kIo, "cannot rewrite '" + path + "'");
  return history;
}

}  // namespace skysep::learner
