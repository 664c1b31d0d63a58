#include "integrations/bluesky/scn.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <set>

#include <fmt/format.h>

#include "common/checkpoint_file.h"
#include "common/error.h"

namespace skysep::bluesky {
namespace {

constexpr double kDeg = M_PI / 180.0;
constexpr size_t kMaxFileBytes = 64u << 20;

// openap v2.4's limits_fixwing (vminer, vmaxer, mmo), as BlueSky 22fdf9e3 loads them.
constexpr TypeEnvelope kEnvelopes[] = {
    {"B744", 72, 180, 0.87}, {"A388", 68, 170, 0.87}, {"A359", 72, 174, 0.87},
    {"B788", 70, 170, 0.87}, {"B77W", 73, 170, 0.86}, {"MD11", 73, 170, 0.86},
    {"A343", 69, 169, 0.83}, {"B763", 68, 171, 0.82}, {"A320", 67, 163, 0.80},
    {"B738", 72, 161, 0.80},
};

std::string Upper(std::string_view s) {
  std::string u(s);
  for (char& c : u) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return u;
}

std::string Trim(std::string_view s) {
  size_t a = 0, b = s.size();
  while (a < b && std::isspace(static_cast<unsigned char>(s[a]))) ++a;
  while (b > a && std::isspace(static_cast<unsigned char>(s[b - 1]))) --b;
  return std::string(s.substr(a, b - a));
}

// All of `s` as a finite number.
std::optional<double> Number(const std::string& s) {
  if (s.empty()) return std::nullopt;
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (end != s.c_str() + s.size() || !std::isfinite(v)) return std::nullopt;
  return v;
}

// bluesky/stack/argparser.py's re_getarg: an argument ends at whitespace or a comma, and one
// comma (with whitespace around it) separates two; "a,,b" holds an empty argument.
std::vector<std::string> SplitArgs(std::string_view s) {
  std::vector<std::string> out;
  size_t i = 0;
  while (i < s.size() && std::isspace(static_cast<unsigned char>(s[i]))) ++i;
  while (i < s.size()) {
    size_t j = i;
    while (j < s.size() && s[j] != ',' && !std::isspace(static_cast<unsigned char>(s[j]))) ++j;
    out.emplace_back(s.substr(i, j - i));
    while (j < s.size() && std::isspace(static_cast<unsigned char>(s[j]))) ++j;
    if (j < s.size() && s[j] == ',') ++j;
    while (j < s.size() && std::isspace(static_cast<unsigned char>(s[j]))) ++j;
    i = j;
  }
  return out;
}

struct Aircraft {
  std::string id;
  int line = 0;
  LatLon pos;
  double heading_deg = 0;
  double altitude_m = 0;
  double speed = 0;  // CAS m/s, or a Mach number
  bool mach = false;
  bool has_target = false;
  LatLon target;
  int target_line = 0;
};

// Commands that set up BlueSky (detection, resolution, display, the clock) but not the state at
// t = 0: accepted and not represented.
const std::set<std::string>& SettingCommands() {
  static const std::set<std::string> s = {
      "ASAS",       "CDMETHOD",  "ZONEDH",   "PZDH",      "DHPZ",     "PZHEIGHT",  "DTLOOK",
      "DTNOLOOK",   "RFACH",     "RESOFACH", "HRFAC",     "HRESOFAC", "RFACV",     "RESOFACV",
      "RESO",       "RESOOFF",   "NORESO",   "PRIORULES", "RSZONER",  "RESOZONER", "RSZONEDH",
      "RESOZONEDH", "PLUGINS",   "PLUGIN",   "PLUG-IN",   "PLUG-INS", "POLYLINE",  "LINES",
      "POLYLINES",  "LINE",      "CIRCLE",   "BOX",       "COLOR",    "COLOUR",    "PAN",
      "ZOOM",       "SWRAD",     "DISP",     "TRAIL",     "DT",       "DTMULT",    "RTF",
      "FF",         "FWD",       "OP",       "RUN",       "HOLD",     "PAUSE",     "ECHO",
      "PRINT",      "SEED",      "SCEN",     "SCENARIO",  "DATE",     "LABEL",     "SYMBOL",
      "FILTERALT",  "CASMACHTHR"};
  return s;
}

class Parser {
 public:
  Parser(const std::string& file, const ImportOptions& options) : file_(file), options_(options) {}

  [[noreturn]] void Fail(const std::string& what) const {
    throw Error(ErrorCode::kParse, fmt::format("{}:{}: {}", file_, line_, what));
  }

  void Line(int line, const std::string& raw) {
    line_ = line;
    std::string text = Trim(raw);
    const size_t hash = text.find('#');
    if (hash != std::string::npos) text = Trim(text.substr(0, hash));
    if (text.empty()) return;
    const size_t gt = text.find('>');
    if (gt == std::string::npos) {
      Fail(
          fmt::format("'{}' is not a command line: expected HH:MM:SS.hh>COMMAND args", Clip(text)));
    }
    if (text.size() < 10) {
      Fail(
          fmt::format("'{}': BlueSky ignores lines shorter than 10 characters (write the time "
                      "as HH:MM:SS.hh)",
                      text));
    }
    const double t = Time(text.substr(0, gt));
    if (t != 0.0) {
      Fail(fmt::format("a command at t = {} s: skysep imports the state at t = 0 only", t));
    }
    const std::string commands = text.substr(gt + 1);
    size_t start = 0;
    while (start <= commands.size()) {
      const size_t semi = commands.find(';', start);
      const std::string one = Trim(
          commands.substr(start, semi == std::string::npos ? std::string::npos : semi - start));
      if (!one.empty()) Command(one);
      if (semi == std::string::npos) break;
      start = semi + 1;
    }
  }

  void Comment(int line, const std::string& text) {
    line_ = line;
    const std::string key = "# skysep-origin:";
    if (text.rfind(key, 0) != 0) return;
    const std::vector<std::string> a = SplitArgs(text.substr(key.size()));
    const auto lat = a.size() == 2 ? Number(a[0]) : std::nullopt;
    const auto lon = a.size() == 2 ? Number(a[1]) : std::nullopt;
    if (!lat || !lon || std::abs(*lat) > 90 || std::abs(*lon) > 180) {
      Fail("'# skysep-origin:' needs LAT,LON in degrees");
    }
    file_origin_ = LatLon{*lat, *lon};
  }

  ImportedScenario Finish() {
    if (aircraft_.empty()) Fail("no aircraft: a scenario needs at least one CRE (or SYN SUPER n)");
    ImportedScenario s;
    s.file = file_;
    const Aircraft& first = aircraft_.front();
    for (const Aircraft& a : aircraft_) {
      if (std::abs(a.altitude_m - first.altitude_m) > 0.5 * kFootM) {
        line_ = a.line;
        Fail(fmt::format(
            "{} flies at {:.0f} ft and {} (line {}) at {:.0f} ft: skysep's airspace "
            "is one flight level",
            a.id, a.altitude_m / kFootM, first.id, first.line, first.altitude_m / kFootM));
      }
    }
    s.altitude_m = first.altitude_m;
    s.separation_m = separation_m_;
    if (options_.origin) {
      s.origin = *options_.origin;
    } else if (file_origin_) {
      s.origin = *file_origin_;
      s.origin_from_file = true;
    } else {
      for (const Aircraft& a : aircraft_) {
        s.origin.lat_deg += a.pos.lat_deg / static_cast<double>(aircraft_.size());
        s.origin.lon_deg += a.pos.lon_deg / static_cast<double>(aircraft_.size());
      }
    }
    const int n = static_cast<int>(aircraft_.size());
    s.scene.Resize(n);
    std::vector<sim::Vec2> points;
    for (int i = 0; i < n; ++i) {
      const Aircraft& a = aircraft_[static_cast<size_t>(i)];
      const sim::Vec2 p = FromLatLon(s.origin, a.pos);
      s.scene.x[i] = p.x();
      s.scene.y[i] = p.y();
      double track = std::fmod(a.heading_deg * kDeg, 2 * M_PI);
      if (track < 0) track += 2 * M_PI;
      s.scene.track[i] = track;
      s.scene.speed[i] =
          a.mach ? MachToTas(a.speed, s.altitude_m) : CasToTas(a.speed, s.altitude_m);
      sim::Vec2 target;
      if (a.has_target) {
        target = FromLatLon(s.origin, a.target);
      } else {
        ++s.without_waypoint;
        target = p + options_.target_ahead_m * sim::Vec2(std::sin(track), std::cos(track));
      }
      s.scene.target_x[i] = target.x();
      s.scene.target_y[i] = target.y();
      points.push_back(p);
      s.ids.push_back(a.id);
    }
    if (!airspace_.empty()) {
      std::vector<sim::Vec2> v;
      for (const LatLon& q : airspace_) v.push_back(FromLatLon(s.origin, q));
      s.scene.airspace = sim::ConvexHull(v);
      s.airspace_from_file = true;
    } else {
      s.scene.airspace = sim::ConvexHull(points);
    }
    return s;
  }

 private:
  static std::string Clip(const std::string& s) {
    return s.size() <= 60 ? s : s.substr(0, 60) + "...";
  }

  double Time(const std::string& stamp) const {
    std::vector<std::string> parts;
    size_t start = 0;
    const std::string t = Trim(stamp);
    while (true) {
      const size_t c = t.find(':', start);
      parts.push_back(t.substr(start, c == std::string::npos ? std::string::npos : c - start));
      if (c == std::string::npos) break;
      start = c + 1;
    }
    const auto h = parts.size() == 3 ? Number(parts[0]) : std::nullopt;
    const auto m = parts.size() == 3 ? Number(parts[1]) : std::nullopt;
    const auto sec = parts.size() == 3 ? Number(parts[2]) : std::nullopt;
    if (!h || !m || !sec || *h < 0 || *m < 0 || *sec < 0 || *h != std::floor(*h) ||
        *m != std::floor(*m)) {
      Fail(fmt::format("'{}' is not a time: expected HH:MM:SS.hh", Clip(t)));
    }
    return *h * 3600 + *m * 60 + *sec;
  }

  void Args(const std::string& cmd, const std::vector<std::string>& a, size_t lo, size_t hi,
            const char* usage) const {
    if (a.size() < lo || a.size() > hi) {
      Fail(fmt::format("{} takes {} argument{}, not {}: {}", cmd,
                       lo == hi ? std::to_string(lo) : fmt::format("{} to {}", lo, hi),
                       hi == 1 ? "" : "s", a.size(), usage));
    }
    for (size_t i = 0; i < a.size(); ++i) {
      if (a[i].empty()) Fail(fmt::format("{}: argument {} is empty: {}", cmd, i + 1, usage));
    }
  }

  // txt2lat / txt2lon: decimal degrees, an N/S (E/W) prefix, or degrees'minutes'seconds.
  double Angle(const std::string& text, bool lat) const {
    const std::string what = lat ? "latitude" : "longitude";
    if (auto v = Number(text)) {
      if (std::abs(*v) > (lat ? 90 : 360)) Fail(fmt::format("{} {} is out of range", what, text));
      return *v;
    }
    std::string t = Upper(text);
    const char pos = lat ? 'N' : 'E', neg = lat ? 'S' : 'W';
    double sign = 1;
    if (!t.empty() && (t[0] == pos || t[0] == neg)) {
      sign = t[0] == neg ? -1 : 1;
      t = t.substr(1);
    }
    std::replace(t.begin(), t.end(), '"', '\'');
    double value = 0, div = 1;
    size_t start = 0;
    bool any = false;
    while (start <= t.size()) {
      const size_t q = t.find('\'', start);
      const std::string part =
          t.substr(start, q == std::string::npos ? std::string::npos : q - start);
      if (!part.empty()) {
        const auto v = Number(part);
        if (!v) {
          Fail(
              fmt::format("'{}' is not a {} (a named waypoint or navaid needs BlueSky's "
                          "navigation data: give it as lat,lon)",
                          Clip(text), what));
        }
        value += std::abs(*v) / div;
        div *= 60;
        any = true;
      }
      if (q == std::string::npos) break;
      start = q + 1;
    }
    if (!any || value > (lat ? 90 : 360)) Fail(fmt::format("'{}' is not a {}", Clip(text), what));
    return sign * value;
  }

  LatLon Position(const std::string& lat, const std::string& lon) const {
    return LatLon{Angle(lat, true), Angle(lon, false)};
  }

  // txt2hdg: degrees true, optionally T-suffixed.
  double Heading(const std::string& text) const {
    std::string t = Upper(text);
    if (t.find('M') != std::string::npos) {
      Fail(
          fmt::format("heading '{}' is magnetic: skysep needs true headings (BlueSky turns "
                      "magnetic ones with its declination table)",
                      Clip(text)));
    }
    t.erase(std::remove(t.begin(), t.end(), 'T'), t.end());
    const auto v = Number(t);
    if (!v) Fail(fmt::format("'{}' is not a heading in degrees", Clip(text)));
    return *v;
  }

  // txt2alt: FLnnn or feet.
  double Altitude(const std::string& text) const {
    const std::string t = Upper(text);
    if (t.rfind("FL", 0) == 0 && t.size() >= 4) {
      const auto v = Number(t.substr(2));
      if (!v || *v != std::floor(*v)) Fail(fmt::format("'{}' is not a flight level", Clip(text)));
      return 100.0 * *v * kFootM;
    }
    const auto v = Number(t);
    if (!v) Fail(fmt::format("'{}' is not an altitude (FLnnn or feet)", Clip(text)));
    return *v * kFootM;
  }

  // txt2spd then vcasormach: a Mach number below 2 (0.8, M.8, M0.8), else CAS in knots.
  void Speed(const std::string& text, Aircraft* a) const {
    std::string t = Upper(text);
    const bool m_given = t.find('M') != std::string::npos;
    for (const auto& [from, to] :
         {std::pair<std::string, std::string>{"M0.", "."}, {"M", "."}, {"..", "."}}) {
      for (size_t p; (p = t.find(from)) != std::string::npos;) t.replace(p, from.size(), to);
    }
    auto v = Number(t);
    if (!v) Fail(fmt::format("'{}' is not a speed (knots CAS, or a Mach number)", Clip(text)));
    if (!((*v > 0.1 && *v < 1.0) || m_given)) *v *= kKnotMps;
    if (!(*v > 0)) Fail(fmt::format("speed '{}': skysep aircraft fly at a positive speed", text));
    a->mach = *v > 0.1 && *v < 2.0;
    a->speed = *v;
  }

  Aircraft* Find(const std::string& cmd, const std::string& id) {
    const auto it = index_.find(Upper(id));
    if (it == index_.end()) Fail(fmt::format("{}: no aircraft '{}' created before", cmd, Clip(id)));
    return &aircraft_[it->second];
  }

  void Add(Aircraft a) {
    if (index_.count(a.id)) {
      Fail(fmt::format("CRE: aircraft '{}' already exists (line {})", a.id,
                       aircraft_[index_[a.id]].line));
    }
    if (static_cast<int>(aircraft_.size()) >= options_.max_aircraft) {
      Fail(fmt::format("more than {} aircraft: skysep's limit", options_.max_aircraft));
    }
    index_[a.id] = aircraft_.size();
    aircraft_.push_back(std::move(a));
  }

  void SetTarget(const std::string& cmd, const std::vector<std::string>& a) {
    if (a.size() == 2 && !a[1].empty()) {
      Fail(
          fmt::format("{}: '{}' names a waypoint, airport or navaid, which needs BlueSky's "
                      "navigation data: give the position as LAT LON",
                      cmd, Clip(a[1])));
    }
    Args(cmd, a, 3, 3, "ACID LAT LON (one waypoint, no altitude or speed)");
    Aircraft* ac = Find(cmd, a[0]);
    if (ac->has_target) {
      Fail(
          fmt::format("{}: {} already has a waypoint (line {}): a skysep aircraft flies to one "
                      "target",
                      cmd, ac->id, ac->target_line));
    }
    ac->target = Position(a[1], a[2]);
    ac->has_target = true;
    ac->target_line = line_;
  }

  static bool Known(const std::string& cmd) {
    static const std::set<std::string> state = {
        "CRE",  "CREATE", "HDG",       "HEADING", "TURN", "SPD", "SPEED",    "ALT",  "ADDWPT",
        "DEST", "SYN",    "SYNTHETIC", "ZONER",   "PZR",  "RPZ", "PZRADIUS", "POLY", "POLYGON"};
    return state.count(cmd) > 0 || SettingCommands().count(cmd) > 0;
  }

  void Command(const std::string& text) {
    std::vector<std::string> a = SplitArgs(text);
    std::string cmd = Upper(a.front());
    a.erase(a.begin());
    // simstack.py: "ACID CMD args" is "CMD ACID args" (and a bare "ACID" is POS, a display).
    if (!Known(cmd) && index_.count(cmd)) {
      if (a.empty()) return;
      const std::string acid = cmd;
      cmd = Upper(a.front());
      a.front() = acid;
    }
    if (cmd == "CREATE") cmd = "CRE";
    if (cmd == "POLYGON") cmd = "POLY";
    if (cmd == "SYNTHETIC") cmd = "SYN";
    if (cmd == "CRE") {
      Args(cmd, a, 7, 7, "CRE ACID,TYPE,LAT,LON,HDG,ALT,SPD");
      Aircraft ac;
      ac.id = Upper(a[0]);
      ac.line = line_;
      ac.pos = Position(a[2], a[3]);
      ac.heading_deg = Heading(a[4]);
      ac.altitude_m = Altitude(a[5]);
      Speed(a[6], &ac);
      Add(std::move(ac));
    } else if (cmd == "HDG" || cmd == "HEADING" || cmd == "TURN") {
      Args(cmd, a, 2, 2, "HDG ACID,HDG");
      Aircraft* ac = Find(cmd, a[0]);
      ac->heading_deg = Heading(a[1]);
      ac->has_target = false;  // BlueSky leaves its route (LNAV off) to hold the heading
    } else if (cmd == "SPD" || cmd == "SPEED") {
      Args(cmd, a, 2, 2, "SPD ACID,SPD");
      Speed(a[1], Find(cmd, a[0]));
    } else if (cmd == "ALT") {
      Args(cmd, a, 2, 3, "ALT ACID,ALT,[VSPD]");
      Find(cmd, a[0])->altitude_m = Altitude(a[1]);
    } else if (cmd == "ADDWPT" || cmd == "DEST") {
      SetTarget(cmd, a);
    } else if (cmd == "SYN") {
      Args(cmd, a, 2, 2, "SYN SUPER N");
      if (Upper(a[0]) != "SUPER") {
        Fail(fmt::format("SYN {}: skysep reads SYN SUPER n only", Clip(Upper(a[0]))));
      }
      const auto n = Number(a[1]);
      if (!n || *n != std::floor(*n) || *n < 1 || *n > options_.max_aircraft) {
        Fail(fmt::format("SYN SUPER {}: n must be a whole number in [1, {}]", Clip(a[1]),
                         options_.max_aircraft));
      }
      Super(static_cast<int>(*n));
    } else if (cmd == "ZONER" || cmd == "PZR" || cmd == "RPZ" || cmd == "PZRADIUS") {
      if (a.size() > 1) Fail(cmd + ": a protected zone per aircraft is not represented");
      if (a.size() == 1) {
        const auto r = Number(a[0]);
        if (!r || *r <= 0) Fail(fmt::format("{} {}: the radius must be a positive NM", cmd, a[0]));
        separation_m_ = *r * kNauticalMileM;
      }
    } else if (cmd == "POLY") {
      if (a.size() < 7 || a.size() % 2 == 0) {
        Fail("POLY takes a name and at least 3 LAT,LON vertices");
      }
      if (Upper(a[0]) != "AIRSPACE") return;  // a drawing
      airspace_.clear();
      for (size_t i = 1; i + 1 < a.size(); i += 2) airspace_.push_back(Position(a[i], a[i + 1]));
    } else if (SettingCommands().count(cmd) == 0) {
      Fail(
          fmt::format("{}: a command skysep cannot represent (it reads CRE, HDG, SPD, ALT, "
                      "ADDWPT, DEST, SYN SUPER, ZONER, POLY and BlueSky's settings)",
                      Clip(cmd)));
    }
  }

  // bluesky/plugins/synthetic.py gensuper: n aircraft 0.5 deg from (0, 0), heading for it, at
  // 20,000 ft and CAS 200 m/s; it resets the simulation first.
  void Super(int n) {
    aircraft_.clear();
    index_.clear();
    for (int i = 0; i < n; ++i) {
      const double angle = 2 * M_PI / n * i;
      Aircraft ac;
      ac.id = "SUP" + std::to_string(i);
      ac.line = line_;
      ac.pos = LatLon{0.5 * -std::cos(angle), 0.5 * std::sin(angle)};
      ac.heading_deg = 360.0 - 360.0 / n * i;
      ac.altitude_m = 20000 * kFootM;
      ac.speed = 200;
      Add(std::move(ac));
    }
  }

  std::string file_;
  ImportOptions options_;
  int line_ = 0;
  std::vector<Aircraft> aircraft_;
  std::map<std::string, size_t> index_;
  std::vector<LatLon> airspace_;
  double separation_m_ = 0;
  std::optional<LatLon> file_origin_;
};

std::string Deg(double v) { return fmt::format("{:.12f}", v); }

}  // namespace

const TypeEnvelope* FindEnvelope(std::string_view type) {
  const std::string t = Upper(type);
  for (const TypeEnvelope& e : kEnvelopes) {
    if (t == e.type) return &e;
  }
  return nullptr;
}

void TasRange(const TypeEnvelope& e, double h_m, double* lo, double* hi) {
  *lo = CasToTas(e.vmin_cas_mps, h_m);
  *hi = std::min(CasToTas(e.vmax_cas_mps, h_m), MachToTas(e.mmo, h_m));
}

std::string AircraftId(int i) { return fmt::format("SK{:04d}", i); }

ExportedScenario WriteScn(const sim::EnvParams& params, const sim::Scene& scene,
                          const ExportOptions& o, const std::string& header) {
  ExportedScenario out;
  const double h = o.flight_level * 100.0 * kFootM;
  const int n = scene.num_aircraft();
  std::string& s = out.text;
  size_t start = 0;
  while (start < header.size()) {
    const size_t nl = header.find('\n', start);
    s += "# " + header.substr(start, nl == std::string::npos ? std::string::npos : nl - start) +
         "\n";
    if (nl == std::string::npos) break;
    start = nl + 1;
  }
  s += fmt::format("# skysep-origin: {},{}\n# skysep-profile: {}\n", Deg(o.origin.lat_deg),
                   Deg(o.origin.lon_deg), sim::ProfileName(params.profile));
  s += fmt::format(
      "# x east, y north about the origin: lat = y / R, lon = x / (R cos lat0), R = {:.0f} m.\n"
      "# Speeds: the CAS (kt) that BlueSky's ISA turns into skysep's TAS at FL{}.\n",
      kEarthRadiusM, o.flight_level);
  std::vector<LatLon> pos(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) {
    pos[static_cast<size_t>(i)] = ToLatLon(o.origin, scene.x[i], scene.y[i]);
    const double cas_kt = TasToCas(scene.speed[i], h) / kKnotMps;
    s += fmt::format("00:00:00.00>CRE {} {} {} {} {} FL{} {}\n", AircraftId(i), o.aircraft_type,
                     Deg(pos[static_cast<size_t>(i)].lat_deg),
                     Deg(pos[static_cast<size_t>(i)].lon_deg), Deg(scene.track[i] / kDeg),
                     o.flight_level, Deg(cas_kt));
  }
  for (int i = 0; i < n; ++i) {
    const LatLon t = ToLatLon(o.origin, scene.target_x[i], scene.target_y[i]);
    s +=
        fmt::format("00:00:00.00>ADDWPT {} {} {}\n", AircraftId(i), Deg(t.lat_deg), Deg(t.lon_deg));
  }
  std::vector<LatLon> corners;
  if (scene.airspace.vertices.size() >= 3) {
    s += "00:00:00.00>POLY AIRSPACE";
    for (const sim::Vec2& v : scene.airspace.vertices) {
      corners.push_back(ToLatLon(o.origin, v.x(), v.y()));
      s += " " + Deg(corners.back().lat_deg) + " " + Deg(corners.back().lon_deg);
    }
    s += "\n";
  }
  s += fmt::format(
      "00:00:00.00>ASAS ON\n00:00:00.00>ZONER {:.10g}\n00:00:00.00>ZONEDH {:.10g}\n"
      "00:00:00.00>DTLOOK {:.10g}\n00:00:00.00>RFACH {:.10g}\n",
      params.separation_m / kNauticalMileM, o.zone_dh_ft, o.lookahead_s, o.resolution_factor);

  // The envelope: speeds that BlueSky's performance model would clip.
  if (const TypeEnvelope* e = FindEnvelope(o.aircraft_type)) {
    double lo, hi;
    TasRange(*e, h, &lo, &hi);
    for (int i = 0; i < n; ++i) {
      if (scene.speed[i] < lo || scene.speed[i] > hi) {
        out.warnings.push_back(fmt::format(
            "{} (aircraft {}): TAS {:.2f} m/s is outside {}'s envelope at FL{}, [{:.1f}, {:.1f}] "
            "m/s: BlueSky will clip it",
            AircraftId(i), i, scene.speed[i], e->type, o.flight_level, lo, hi));
      }
    }
  } else {
    out.warnings.push_back(fmt::format(
        "aircraft type {}: its envelope is not in skysep's table (integrations/bluesky/scn.cc), "
        "so no speed was checked against it",
        o.aircraft_type));
  }
  // Distances: BlueSky's kwikdist against skysep's, over aircraft and airspace vertices.
  std::vector<std::pair<sim::Vec2, LatLon>> pts;
  for (int i = 0; i < n; ++i)
    pts.push_back({{scene.x[i], scene.y[i]}, pos[static_cast<size_t>(i)]});
  for (size_t k = 0; k < corners.size(); ++k)
    pts.push_back({scene.airspace.vertices[k], corners[k]});
  for (size_t i = 0; i < pts.size(); ++i) {
    for (size_t j = i + 1; j < pts.size(); ++j) {
      const double d = (pts[i].first - pts[j].first).norm();
      if (d < 1.0) continue;
      out.max_distance_error = std::max(out.max_distance_error,
                                        std::abs(KwikDistM(pts[i].second, pts[j].second) / d - 1));
    }
  }
  return out;
}

ImportedScenario ParseScn(std::string_view text, const std::string& file,
                          const ImportOptions& options) {
  Parser parser(file, options);
  int line = 0, first = 0;
  std::string pending;
  size_t start = 0;
  while (start < text.size()) {
    const size_t nl = text.find('\n', start);
    const size_t end = nl == std::string_view::npos ? text.size() : nl;
    ++line;
    if (end - start > options.max_line_bytes) {
      throw Error(ErrorCode::kParse,
                  fmt::format("{}:{}: the line is {} bytes, over the limit of {}", file, line,
                              end - start, options.max_line_bytes));
    }
    std::string raw = Trim(text.substr(start, end - start));
    start = end + 1;
    if (pending.empty() && !raw.empty() && raw[0] == '#') {
      parser.Comment(line, raw);
      continue;
    }
    if (raw.empty() && pending.empty()) continue;
    if (pending.empty()) first = line;
    raw = pending + raw;
    if (!raw.empty() && raw.back() == '\\') {  // continues on the next line
      pending = Trim(raw.substr(0, raw.size() - 1)) + " ";
      if (pending.size() > options.max_line_bytes) {
        throw Error(ErrorCode::kParse, fmt::format("{}:{}: the continued line is over {} bytes",
                                                   file, first, options.max_line_bytes));
      }
      continue;
    }
    pending.clear();
    parser.Line(first, raw);
  }
  if (!pending.empty()) parser.Line(first, pending);
  return parser.Finish();
}

std::vector<ImportedScenario> ImportScenarios(const std::string& path,
                                              const ImportOptions& options) {
  namespace fs = std::filesystem;
  std::error_code ec;
  std::vector<std::string> files;
  if (fs::is_directory(path, ec)) {
    for (const auto& e : fs::directory_iterator(path, ec)) {
      if (e.path().extension() == ".scn") files.push_back(e.path().string());
    }
    if (ec) throw Error(ErrorCode::kIo, fmt::format("'{}': {}", path, ec.message()));
    if (files.empty()) {
      throw Error(ErrorCode::kNotFound, fmt::format("'{}': no .scn files in the directory", path));
    }
    std::sort(files.begin(), files.end());
  } else {
    files.push_back(path);
  }
  std::vector<ImportedScenario> out;
  for (const std::string& f : files) {
    const std::string text = ReadBoundedFile(f, "scenario file '" + f + "'", kMaxFileBytes);
    out.push_back(ParseScn(text, f, options));
  }
  return out;
}

}  // namespace skysep::bluesky
