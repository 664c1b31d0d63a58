// scenarios export / import: an eval set as BlueSky scenario files, and BlueSky's files read
// back (integrations/bluesky/scn.h).
#include <cmath>
#include <filesystem>
#include <iostream>

#include <fmt/format.h>

#include "cli/commands.h"
#include "cli/scenarios.h"
#include "common/checkpoint_file.h"
#include "common/error.h"
#include "common/log.h"
#include "common/seeds.h"
#include "common/sim/env.h"
#include "common/sim/reference_policies.h"
#include "integrations/bluesky/scn.h"

namespace skysep::cli {
namespace {

namespace bsk = skysep::bluesky;

std::optional<bsk::LatLon> ParseOrigin(const std::string& text) {
  if (text.empty()) return std::nullopt;
  const size_t comma = text.find(',');
  double lat = NAN, lon = NAN;
  try {
    size_t a = 0, b = 0;
    if (comma != std::string::npos) {
      lat = std::stod(text.substr(0, comma), &a);
      lon = std::stod(text.substr(comma + 1), &b);
      if (a != comma || b != text.size() - comma - 1) lat = NAN;
    }
  } catch (const std::exception&) {
    lat = NAN;
  }
  if (!std::isfinite(lat) || !std::isfinite(lon) || std::abs(lat) > 89 || std::abs(lon) > 180) {
    throw Error(ErrorCode::kInvalidArgument,
                "--origin = '" + text +
                    "': must be LAT,LON in degrees (|LAT| <= 89, |LON| <= 180), as in 0,0");
  }
  return bsk::LatLon{lat, lon};
}

double MinSeparation(const sim::Scene& s) {
  double best = INFINITY;
  for (int i = 0; i < s.num_aircraft(); ++i) {
    for (int j = i + 1; j < s.num_aircraft(); ++j) {
      best = std::min(best, std::hypot(s.x[i] - s.x[j], s.y[i] - s.y[j]));
    }
  }
  return best;
}

// What the profile will make of an imported scenario, one line each.
std::vector<std::string> ProfileNotes(const bsk::ImportedScenario& s, const sim::EnvParams& p) {
  std::vector<std::string> notes;
  int outside = 0;
  for (int i = 0; i < s.scene.num_aircraft(); ++i) {
    const double v = s.scene.speed[i];
    if (v < p.min_speed_mps - 1e-9 || v > p.max_speed_mps + 1e-9) ++outside;
  }
  if (outside > 0) {
    notes.push_back(fmt::format(
        "{}: {} aircraft fly outside the {} profile's speeds [{:.0f}, {:.0f}] m/s (TAS {:.1f} "
        "to {:.1f}); the dynamics clip them at the first step",
        s.file, outside, sim::ProfileName(p.profile), p.min_speed_mps, p.max_speed_mps,
        s.scene.speed.minCoeff(), s.scene.speed.maxCoeff()));
  }
  if (s.separation_m > 0 && std::abs(s.separation_m - p.separation_m) > 0.5) {
    notes.push_back(
        fmt::format("{}: ZONER is {:.0f} m; skysep counts intrusions at the {} profile's {:.0f} m "
                    "(set env.separation_m to match)",
                    s.file, s.separation_m, sim::ProfileName(p.profile), p.separation_m));
  }
  if (s.without_waypoint > 0) {
    notes.push_back(
        fmt::format("{}: {} aircraft have no waypoint: each flies to a point 1,000 km "
                    "ahead along its heading",
                    s.file, s.without_waypoint));
  }
  return notes;
}

constexpr const char* kStatesHeader =
    "scenario,file,aircraft,id,x_m,y_m,track_rad,speed_mps,target_x_m,target_y_m\n";

// Every aircraft of `s` as states.csv rows, full precision.
std::string StatesRows(size_t scenario, const std::string& file, const sim::Scene& s,
                       const std::vector<std::string>& ids) {
  std::string out;
  for (int i = 0; i < s.num_aircraft(); ++i) {
    out += fmt::format("{},{},{},{},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g}\n", scenario,
                       file, i, ids[static_cast<size_t>(i)], s.x[i], s.y[i], s.track[i], s.speed[i],
                       s.target_x[i], s.target_y[i]);
  }
  return out;
}

void AddExport(CLI::App* parent, CommandContext* ctx) {
  CLI::App* cmd = parent->add_subcommand(
      "export", "Write the scenarios of an eval set as BlueSky scenario files (.scn)");
  auto common = AddCommonOptions(cmd);
  struct Flags : SimFlags {
    std::string format = "scn";
    int episodes = 100;
    std::string out, origin, type = "B744", resolution = "mvp:bluesky";
    int flight_level = 300;
  };
  auto f = std::make_shared<Flags>();
  cmd->add_option("--format", f->format, "File format (BlueSky's scn)")
      ->check(CLI::IsMember({"scn"}))
      ->capture_default_str();
  cmd->add_option("--episodes", f->episodes, "Scenarios of the set to write (from the first)")
      ->check(CLI::Range(1, 1000000))
      ->capture_default_str();
  AddSimFlags(cmd, f.get());
  cmd->add_option("--out", f->out, "Directory for scenario-NNNNN.scn and states.csv (new or empty)")
      ->required();
  cmd->add_option("--origin", f->origin,
                  "LAT,LON of skysep's x = y = 0 (default 0,0: on the equator BlueSky's flat-earth "
                  "distances are skysep's within 0.01 %)");
  cmd->add_option("--type", f->type, "BlueSky aircraft type of every aircraft")
      ->capture_default_str();
  cmd->add_option("--flight-level", f->flight_level, "Flight level of every aircraft")
      ->check(CLI::Range(10, 600))
      ->capture_default_str();
  cmd->add_option("--resolution", f->resolution,
                  "MVP whose look-ahead and margin BlueSky gets (DTLOOK, RFACH): mvp, "
                  "mvp:SECONDS[:MARGIN] or mvp:bluesky")
      ->capture_default_str();
  cmd->callback([ctx, common, f] {
    ctx->action = [common, f] {
      RefuseNonSimulationOverrides(*common, "scenarios export");
      const pb::Config config = Prepare(*common, f->Overrides(), false, nullptr, false);
      const sim::EnvParams params = sim::ResolveEnvParams(config.env());
      const uint64_t seed = config.run().seed();
      const std::optional<sim::MvpOptions> mvp = sim::ParseMvpName(f->resolution);
      if (!mvp) {
        throw Error(ErrorCode::kInvalidArgument,
                    "--resolution = '" + f->resolution +
                        "': must be mvp, mvp:SECONDS, mvp:SECONDS:MARGIN or mvp:bluesky");
      }
      bsk::ExportOptions o;
      if (auto origin = ParseOrigin(f->origin)) o.origin = *origin;
      o.aircraft_type = f->type;
      o.flight_level = f->flight_level;
      o.lookahead_s = mvp->lookahead_s;
      o.resolution_factor = mvp->resolution_margin;
      if (o.aircraft_type.empty() || o.aircraft_type.size() > 8 ||
          o.aircraft_type.find_first_of(" ,;#>\\\t") != std::string::npos) {
        throw Error(ErrorCode::kInvalidArgument,
                    "--type = '" + f->type +
                        "': must be a BlueSky type name (1 to 8 characters, "
                        "no spaces or separators), as in B744");
      }
      namespace fs = std::filesystem;
      std::error_code ec;
      if (fs::exists(f->out, ec)) {
        if (!fs::is_directory(f->out, ec) || !fs::is_empty(f->out, ec)) {
          throw Error(ErrorCode::kInvalidArgument,
                      "--out = '" + f->out + "': must be a new or empty directory");
        }
      }
      fs::create_directories(f->out, ec);
      if (ec) throw Error(ErrorCode::kIo, "--out = '" + f->out + "': " + ec.message());

      auto logger = log::Get("scenarios");
      if (const bsk::TypeEnvelope* e = bsk::FindEnvelope(o.aircraft_type)) {
        double lo, hi;
        bsk::TasRange(*e, o.flight_level * 100.0 * bsk::kFootM, &lo, &hi);
        if (params.min_speed_mps < lo || params.max_speed_mps > hi) {
          logger->warn(
              "{} at FL{} flies TAS [{:.1f}, {:.1f}] m/s in BlueSky's OpenAP model: the "
              "profile's [{:.0f}, {:.0f}] m/s does not fit, so BlueSky clips what a "
              "policy asks for (B744 at FL300 fits)",
              e->type, o.flight_level, lo, hi, params.min_speed_mps, params.max_speed_mps);
        }
      }
      sim::Env env(params, sim::EnvSeed(seed, 0, 0));
      std::string states = kStatesHeader;
      double worst = 0;
      int warned = 0;
      for (int e = 0; e < f->episodes; ++e) {
        env.Reset();
        const sim::Scene& s = env.scene();
        const std::string name = fmt::format("scenario-{:05d}.scn", e);
        const std::string header = fmt::format(
            "skysep: {}, scenario {} of the eval set of seed {}, {} profile, {} aircraft, "
            "separation {:.0f} m\n`skysep eval --seed {} --episodes {} --profile {} --aircraft {}` "
            "flies it as its last episode.",
            name, e, seed, sim::ProfileName(params.profile), s.num_aircraft(), params.separation_m,
            seed, e + 1, sim::ProfileName(params.profile), params.num_aircraft);
        const bsk::ExportedScenario x = bsk::WriteScn(params, s, o, header);
        for (const std::string& w : x.warnings) {
          if (warned++ < 10) logger->warn("{}: {}", name, w);
        }
        worst = std::max(worst, x.max_distance_error);
        WriteFileAtomic(f->out + "/" + name, x.text);
        std::vector<std::string> ids;
        for (int i = 0; i < s.num_aircraft(); ++i) ids.push_back(bsk::AircraftId(i));
        states += StatesRows(static_cast<size_t>(e), name, s, ids);
      }
      if (warned > 10) logger->warn("... and {} more speed warnings", warned - 10);
      WriteFileAtomic(f->out + "/states.csv", states);
      logger->info(
          "wrote {} scenarios to {} ({} at FL{}, origin {:.4f},{:.4f}); BlueSky's flat-earth "
          "distances differ from skysep's by at most {:.4f} %",
          f->episodes, f->out, o.aircraft_type, o.flight_level, o.origin.lat_deg, o.origin.lon_deg,
          100 * worst);
      if (worst > 1e-3) {
        logger->warn(
            "distances differ by more than 0.1 %: an origin nearer the equator keeps "
            "BlueSky's geometry skysep's");
      }
      return 0;
    };
  });
}

void AddImport(CLI::App* parent, CommandContext* ctx) {
  CLI::App* cmd = parent->add_subcommand(
      "import", "Read BlueSky scenario files (.scn) and show the initial states skysep flies");
  auto common = AddCommonOptions(cmd);
  struct Flags : SimFlags {
    std::string path, origin, csv;
  };
  auto f = std::make_shared<Flags>();
  cmd->add_option("path", f->path, "A .scn file or a directory of them")->required();
  cmd->add_option("--origin", f->origin,
                  "LAT,LON of skysep's x = y = 0 (default: the file's skysep-origin comment, "
                  "else the aircraft's mean position)");
  cmd->add_option("--profile", f->profile, "paper or atcenv: the profile the notes compare with")
      ->check(CLI::IsMember({"paper", "atcenv"}, CLI::ignore_case));
  cmd->add_option("--states-csv", f->csv,
                  "Also write every aircraft's initial state (x, y, track, speed, target)");
  cmd->callback([ctx, common, f] {
    ctx->action = [common, f] {
      RefuseNonSimulationOverrides(*common, "scenarios import");
      const pb::Config config = Prepare(*common, f->Overrides(), false, nullptr, false);
      const sim::EnvParams params = sim::ResolveEnvParams(config.env());
      bsk::ImportOptions io;
      io.origin = ParseOrigin(f->origin);
      const std::vector<bsk::ImportedScenario> all = bsk::ImportScenarios(f->path, io);
      auto logger = log::Get("scenarios");
      std::cout << fmt::format("{:<28} {:>8} {:>6} {:>15} {:>12} {:>10} {:>9}\n", "file",
                               "aircraft", "FL", "TAS m/s", "min sep km", "area km2", "origin");
      std::string csv = kStatesHeader;
      for (size_t k = 0; k < all.size(); ++k) {
        const bsk::ImportedScenario& s = all[k];
        const std::string name = std::filesystem::path(s.file).filename().string();
        std::cout << fmt::format(
            "{:<28} {:>8} {:>6.0f} {:>7.1f}-{:<7.1f} {:>12.2f} {:>10.0f} {:>9}\n", name,
            s.scene.num_aircraft(), s.altitude_m / bsk::kFootM / 100, s.scene.speed.minCoeff(),
            s.scene.speed.maxCoeff(), MinSeparation(s.scene) / 1000,
            sim::Area(s.scene.airspace) / 1e6,
            io.origin ? "--origin" : (s.origin_from_file ? "file" : "mean"));
        for (const std::string& n : ProfileNotes(s, params)) logger->warn("{}", n);
        csv += StatesRows(k, name, s.scene, s.ids);
      }
      if (!f->csv.empty()) WriteFileAtomic(f->csv, csv);
      logger->info("read {} scenario{} from {}", all.size(), all.size() == 1 ? "" : "s", f->path);
      return 0;
    };
  });
}

}  // namespace

evaluation::ScenarioSet ImportedSet(const std::string& path, const std::string& origin,
                                    const sim::EnvParams& params, uint64_t seed) {
  bsk::ImportOptions io;
  io.origin = ParseOrigin(origin);
  std::vector<bsk::ImportedScenario> all = bsk::ImportScenarios(path, io);
  evaluation::ScenarioSet set;
  set.params = params;
  set.seed = seed;
  set.source = path;
  int lo = 1 << 30, hi = 0;
  auto logger = log::Get("eval");
  for (bsk::ImportedScenario& s : all) {
    for (const std::string& n : ProfileNotes(s, params)) logger->warn("{}", n);
    lo = std::min(lo, s.scene.num_aircraft());
    hi = std::max(hi, s.scene.num_aircraft());
    set.scenes.push_back(std::move(s.scene));
  }
  set.params.num_aircraft = hi;
  set.params.num_aircraft_min = lo == hi ? 0 : lo;
  set.episodes = static_cast<int>(set.scenes.size());
  return set;
}

void AddScenariosCommand(CLI::App* app, CommandContext* ctx) {
  CLI::App* cmd = app->add_subcommand(
      "scenarios", "Scenario files for BlueSky: export an eval set, import .scn");
  cmd->require_subcommand(1);
  AddExport(cmd, ctx);
  AddImport(cmd, ctx);
}

}  // namespace skysep::cli
