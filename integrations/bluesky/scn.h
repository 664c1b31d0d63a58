// BlueSky scenario files (.scn): skysep scenarios written as BlueSky commands, and BlueSky
// scenarios read back as skysep initial states. Torch-free.
//
// A file is lines `HH:MM:SS.hh>COMMAND args` (arguments split at whitespace or one comma; `;`
// separates commands; `#` starts a comment; a trailing `\` continues the line), as
// bluesky/stack/simstack.py reads it. skysep imports the state at t = 0 and refuses, naming the
// file and line, every line it cannot represent (a later time, an unknown command, a second
// flight level, a route of several waypoints), never skipping one silently.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "common/sim/params.h"
#include "common/sim/scene.h"
#include "integrations/bluesky/geo.h"

namespace skysep::bluesky {

// An aircraft type's cruise envelope in BlueSky's OpenAP model (openap v2.4 limits, as
// bluesky/traffic/performance/openap/perfoap.py applies them: CAS in [vminer, vmaxer], Mach
// at most mmo).
struct TypeEnvelope {
  const char* type;
  double vmin_cas_mps, vmax_cas_mps, mmo;
};
// nullptr for a type the table does not hold.
const TypeEnvelope* FindEnvelope(std::string_view type);
// The true airspeeds the envelope allows at altitude h (m).
void TasRange(const TypeEnvelope& e, double h_m, double* lo, double* hi);

struct ExportOptions {
  LatLon origin;  // the projection's centre (skysep's x = y = 0)
  std::string aircraft_type = "B744";
  int flight_level = 300;           // every aircraft flies at it
  double lookahead_s = 300;         // DTLOOK: the look-ahead of BlueSky's conflict detection
  double resolution_factor = 1.01;  // RFACH: BlueSky's resolution margin (x ZONER)
  double zone_dh_ft = 1000;         // ZONEDH: half the protected zone's height
};

struct ExportedScenario {
  std::string text;                   // the .scn file
  std::vector<std::string> warnings;  // aircraft whose speed the type's envelope would clip
  double max_distance_error = 0;      // largest |BlueSky distance / skysep distance - 1| over
                                      // every pair of aircraft and airspace vertices
};

// Aircraft i's id in exported files: SK0000, SK0001, ...
std::string AircraftId(int i);

// One scenario as a .scn file: a comment header (`header`, then the origin as
// `# skysep-origin: LAT,LON` so that an import recovers skysep's positions exactly, and
// `# skysep-profile: NAME` for integrations/bluesky/fly.py's measures), one CRE per
// aircraft (true heading; CAS in knots that aero.vcas2tas turns back into skysep's TAS), its
// target as its only waypoint (ADDWPT), the airspace (POLY AIRSPACE), then ASAS ON, ZONER
// (the profile's separation), ZONEDH, DTLOOK and RFACH, all at t = 0 after the aircraft.
ExportedScenario WriteScn(const sim::EnvParams& params, const sim::Scene& scene,
                          const ExportOptions& options, const std::string& header);

struct ImportOptions {
  std::optional<LatLon> origin;  // default: the file's skysep-origin, else the aircraft's mean
  double target_ahead_m = 1e6;   // an aircraft with no waypoint flies to a point this far ahead
  size_t max_line_bytes = 64 * 1024;
  int max_aircraft = 1000;
};

struct ImportedScenario {
  std::string file;
  sim::Scene scene;  // airspace: POLY AIRSPACE when given, else the aircraft's convex hull
  std::vector<std::string> ids;
  double altitude_m = 0;
  double separation_m = 0;  // ZONER when the file sets it, else 0
  bool airspace_from_file = false;
  int without_waypoint = 0;  // aircraft given a target target_ahead_m along their heading
  LatLon origin;
  bool origin_from_file = false;
};

// Parses one file's text. Throws Error(kParse) naming `file`, the line and what is wrong.
ImportedScenario ParseScn(std::string_view text, const std::string& file,
                          const ImportOptions& options = {});

// A .scn file, or every *.scn of a directory in name order. Throws Error(kNotFound) for a
// missing path or a directory without .scn files, Error(kParse) as ParseScn.
std::vector<ImportedScenario> ImportScenarios(const std::string& path,
                                              const ImportOptions& options = {});

}  // namespace skysep::bluesky
