// BlueSky scenario files: skysep's scenarios out and back, BlueSky's arithmetic, bad files.
#include "integrations/bluesky/scn.h"

#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "actor/evaluate.h"
#include "common/seeds.h"
#include "common/sim/env.h"
#include "common/sim/mvp.h"
#include "common/sim/reference_policies.h"
#include "proto/config.pb.h"
#include "tests/testing/errors.h"

namespace skysep::bluesky {
namespace {

using testing::ErrorOf;
using testing::Has;

sim::EnvParams Params(pb::Profile profile) {
  pb::EnvConfig c;
  c.set_profile(profile);
  return sim::ResolveEnvParams(c);
}

double AngleDiff(double a, double b) {
  const double d = std::fmod(std::abs(a - b), 2 * M_PI);
  return std::min(d, 2 * M_PI - d);
}

// The round trip: 200 exported scenarios per profile re-import within 1 m, 0.01 deg and
// 0.01 m/s, and BlueSky's distances match skysep's within 0.1 %.
TEST(ScnTest, TwoHundredScenariosPerProfileRoundTrip) {
  for (const pb::Profile profile : {pb::PAPER, pb::ATCENV}) {
    const sim::EnvParams params = Params(profile);
    sim::Env env(params, sim::EnvSeed(7, 0, 0));
    double worst_pos = 0, worst_track = 0, worst_speed = 0, worst_dist = 0;
    for (int e = 0; e < 200; ++e) {
      env.Reset();
      const sim::Scene& s = env.scene();
      const ExportedScenario x = WriteScn(params, s, ExportOptions{}, "test");
      EXPECT_TRUE(x.warnings.empty()) << x.warnings.front();
      worst_dist = std::max(worst_dist, x.max_distance_error);
      const ImportedScenario back = ParseScn(x.text, "s.scn");
      ASSERT_EQ(back.scene.num_aircraft(), s.num_aircraft());
      EXPECT_TRUE(back.origin_from_file);
      EXPECT_TRUE(back.airspace_from_file);
      EXPECT_EQ(back.without_waypoint, 0);
      EXPECT_NEAR(back.separation_m, params.separation_m, 1e-6);
      EXPECT_NEAR(back.altitude_m, 300 * 100 * kFootM, 1e-9);
      for (int i = 0; i < s.num_aircraft(); ++i) {
        EXPECT_EQ(back.ids[static_cast<size_t>(i)], AircraftId(i));
        worst_pos = std::max({worst_pos, std::abs(back.scene.x[i] - s.x[i]),
                              std::abs(back.scene.y[i] - s.y[i]),
                              std::abs(back.scene.target_x[i] - s.target_x[i]),
                              std::abs(back.scene.target_y[i] - s.target_y[i])});
        worst_track = std::max(worst_track, AngleDiff(back.scene.track[i], s.track[i]));
        worst_speed = std::max(worst_speed, std::abs(back.scene.speed[i] - s.speed[i]));
      }
      ASSERT_EQ(back.scene.airspace.vertices.size(), s.airspace.vertices.size());
      EXPECT_NEAR(sim::Area(back.scene.airspace), sim::Area(s.airspace), 1.0);
    }
    EXPECT_LE(worst_pos, 1.0);
    EXPECT_LE(worst_track * 180 / M_PI, 0.01);
    EXPECT_LE(worst_speed, 0.01);
    EXPECT_LE(worst_dist, 1e-3);
    // In fact far tighter: 12 decimals of a degree, and the ISA inverted to rounding.
    EXPECT_LE(worst_pos, 1e-3);
    EXPECT_LE(worst_speed, 1e-8);
  }
}

// Imported scenes fly as the env's own: the same metrics, bit for bit, for the scenes as
// generated (Env::ResetTo against Env::Reset).
TEST(ScnTest, ResetToFliesTheSameEpisodes) {
  const sim::EnvParams params = Params(pb::PAPER);
  std::vector<sim::Scene> scenes;
  sim::Env env(params, sim::EnvSeed(3, 0, 0));
  for (int e = 0; e < 4; ++e) {
    env.Reset();
    scenes.push_back(env.scene());
  }
  for (const char* name : {"no-drift", "mvp"}) {
    auto p1 = sim::MakeReferencePolicy(name, 1, params);
    auto p2 = sim::MakeReferencePolicy(name, 1, params);
    const actor::EvalResult a = actor::Evaluate(params, p1.get(), 4, sim::EnvSeed(3, 0, 0));
    const actor::EvalResult b = actor::Evaluate(params, p2.get(), scenes);
    ASSERT_EQ(a.episodes.size(), b.episodes.size());
    for (size_t k = 0; k < a.episodes.size(); ++k) {
      for (const sim::EpisodeMeasure& m : sim::EpisodeMeasures()) {
        EXPECT_EQ(m.of(a.episodes[k]), m.of(b.episodes[k])) << name << " " << m.key;
      }
    }
  }
}

TEST(ScnTest, ResetToRefusesWhatTheEnvCannotFly) {
  const sim::EnvParams params = Params(pb::PAPER);
  sim::Env env(params, 1);
  env.Reset();
  sim::Scene s = env.scene();
  s.speed[3] = std::nan("");
  EXPECT_TRUE(Has(ErrorOf([&] { env.ResetTo(s); }, ErrorCode::kInvalidArgument), "aircraft 3"));
  sim::Scene empty;
  EXPECT_TRUE(Has(ErrorOf([&] { env.ResetTo(empty); }, ErrorCode::kInvalidArgument), "0 aircraft"));
}

// bluesky/tools/aero.py, as ../shared/thirdparty/README.md quotes it: 250 kt CAS at FL200 is
// TAS 172.83655781199067 m/s.
TEST(ScnTest, AtmosphereIsBlueSkys) {
  EXPECT_NEAR(CasToTas(250 * kKnotMps, 20000 * kFootM), 172.83655781199067, 1e-9);
  for (double h : {0.0, 5000.0, 9144.0, 11000.0, 12500.0}) {
    for (double tas : {150.0, 200.0, 250.0}) {
      EXPECT_NEAR(CasToTas(TasToCas(tas, h), h), tas, 1e-9) << h;
    }
  }
  EXPECT_NEAR(MachToTas(1.0, 0), std::sqrt(1.4 * 287.05287 * 288.15), 1e-9);
  // B744 at FL300 keeps every skysep speed; an A320 there does not.
  double lo, hi;
  TasRange(*FindEnvelope("b744"), 9144, &lo, &hi);
  EXPECT_LT(lo, 200);
  EXPECT_GT(hi, 250);
  TasRange(*FindEnvelope("A320"), 9144, &lo, &hi);
  EXPECT_LT(hi, 250);
  EXPECT_EQ(FindEnvelope("ZZZZ"), nullptr);
}

TEST(ScnTest, EnvelopeWarningsNameTheAircraft) {
  const sim::EnvParams params = Params(pb::PAPER);
  sim::Env env(params, 1);
  env.Reset();
  sim::Scene s = env.scene();
  s.speed[5] = 249.9;
  ExportOptions o;
  o.aircraft_type = "A320";
  const ExportedScenario x = WriteScn(params, s, o, "");
  bool named = false;
  for (const std::string& w : x.warnings) named |= Has(w, "SK0005") && Has(w, "A320");
  EXPECT_TRUE(named);
  o.aircraft_type = "ZZZZ";
  const ExportedScenario y = WriteScn(params, s, o, "");
  ASSERT_EQ(y.warnings.size(), 1u);
  EXPECT_TRUE(Has(y.warnings[0], "not in skysep's table"));
}

// The projection: on the equator BlueSky's kwikdist is skysep's distance within 1 - cos(lat);
// at 52 N it is not within 0.1 % (the export warns then).
TEST(ScnTest, DistancesAboutTheOrigin) {
  const sim::EnvParams params = Params(pb::PAPER);
  sim::Env env(params, 2);
  env.Reset();
  ExportOptions o;
  EXPECT_LT(WriteScn(params, env.scene(), o, "").max_distance_error, 1e-4);
  o.origin = {52.0, 4.0};
  EXPECT_GT(WriteScn(params, env.scene(), o, "").max_distance_error, 1e-3);
  const LatLon p = ToLatLon(o.origin, 1234.5, -6789.25);
  const sim::Vec2 q = FromLatLon(o.origin, p);
  EXPECT_NEAR(q.x(), 1234.5, 1e-6);
  EXPECT_NEAR(q.y(), -6789.25, 1e-6);
}

TEST(ScnTest, ReadsBlueSkysSyntax) {
  const std::string text =
      "# a comment\n"
      "\n"
      "00:00:00.00>CRE KL1,B744,N0.1,E0.2,090,FL300,280  # trailing comment\n"
      "00:00:00.00>cre KL2 B744 -0.1 0.2 270T 30000 M0.80\n"
      "00:00:00.00>CRE KL3, A320, S0.05, W0.1, 45, FL300, \\\n"
      "   250\n"
      "00:00:00.00>HDG KL3 180; KL3 SPD 260\n"  // BlueSky's "ACID CMD" order too
      "00:00:00.00>ADDWPT KL1 0.1 3.0\n"
      "00:00:00.00>DEST KL2 -0.1,-3.0\n"
      "00:00:00.00>ZONER 5; DTLOOK 300; ASAS ON; RESO MVP\n";
  const ImportedScenario s = ParseScn(text, "a.scn");
  ASSERT_EQ(s.scene.num_aircraft(), 3);
  EXPECT_EQ(s.ids[1], "KL2");
  EXPECT_NEAR(s.separation_m, 5 * kNauticalMileM, 1e-9);
  EXPECT_FALSE(s.origin_from_file);
  EXPECT_NEAR(s.origin.lat_deg, (0.1 - 0.1 - 0.05) / 3, 1e-12);
  EXPECT_NEAR(s.scene.track[0], M_PI / 2, 1e-12);
  EXPECT_NEAR(s.scene.track[1], 3 * M_PI / 2, 1e-12);
  EXPECT_NEAR(s.scene.track[2], M_PI, 1e-12);  // HDG
  const double h = 30000 * kFootM;
  EXPECT_NEAR(s.scene.speed[0], CasToTas(280 * kKnotMps, h), 1e-9);
  EXPECT_NEAR(s.scene.speed[1], MachToTas(0.8, h), 1e-9);
  EXPECT_NEAR(s.scene.speed[2], CasToTas(260 * kKnotMps, h), 1e-9);  // SPD
  EXPECT_EQ(s.without_waypoint, 1);                                  // KL3 holds its heading
  const sim::Vec2 p0(s.scene.x[0], s.scene.y[0]);
  const sim::Vec2 t0(s.scene.target_x[0], s.scene.target_y[0]);
  EXPECT_NEAR((t0 - p0).y(), 0, 1e-6);                       // due east
  EXPECT_NEAR(s.scene.target_x[2] - s.scene.x[2], 0, 1e-6);  // 1,000 km south
  EXPECT_NEAR(s.scene.target_y[2] - s.scene.y[2], -1e6, 1e-3);
  EXPECT_FALSE(s.airspace_from_file);
}

// bluesky/plugins/synthetic.py's SUPER: n aircraft 0.5 deg from the centre, heading for it, at
// 20,000 ft and CAS 200 m/s.
TEST(ScnTest, SynSuperIsBlueSkysSuperConflict) {
  const ImportedScenario s =
      ParseScn("00:00:00.00>CRE X B744 1 1 0 FL300 250\n00:00:00.00>SYN SUPER 8\n", "super.scn");
  ASSERT_EQ(s.scene.num_aircraft(), 8);  // SYN resets what came before
  EXPECT_EQ(s.ids[0], "SUP0");
  EXPECT_NEAR(s.origin.lat_deg, 0, 1e-12);
  const double r = 0.5 * M_PI / 180 * kEarthRadiusM;
  for (int i = 0; i < 8; ++i) {
    EXPECT_NEAR(std::hypot(s.scene.x[i], s.scene.y[i]), r, 1e-6) << i;
    // Heading for the centre.
    EXPECT_NEAR(AngleDiff(s.scene.track[i], sim::Bearing(s.scene.x[i], s.scene.y[i], 0, 0)), 0,
                1e-9)
        << i;
    EXPECT_NEAR(s.scene.speed[i], CasToTas(200, 20000 * kFootM), 1e-9);
  }
  EXPECT_EQ(s.without_waypoint, 8);
}

// Every line skysep cannot represent is refused with the file and line.
TEST(ScnTest, RefusesWhatItCannotRepresent) {
  const std::string cre = "00:00:00.00>CRE A B744 0 0 90 FL300 250\n";
  struct Case {
    std::string text, expect;
  };
  const Case cases[] = {
      {cre + "00:00:00.00>FOO A\n", "f.scn:2: FOO: a command skysep cannot represent"},
      {cre + "00:00:00.00>HDG A\n", "f.scn:2: HDG takes 2 arguments, not 1"},
      {"00:00:00.00>CRE A B744 0 0 90 FL300\n", "f.scn:1: CRE takes 7 arguments, not 6"},
      {"00:00:00.00>CRE A B744 0,,90 FL300 250\n", "CRE: argument 4 is empty"},
      {"00:00:00.00>CRE A B744 zero 0 90 FL300 250\n", "f.scn:1: 'zero' is not a latitude"},
      {"00:00:00.00>CRE A B744 0 0 ninety FL300 250\n", "'ninety' is not a heading"},
      {"00:00:00.00>CRE A B744 0 0 90 FLabc 250\n", "'FLabc' is not a flight level"},
      {"00:00:00.00>CRE A B744 0 0 90 FL300 fast\n", "'fast' is not a speed"},
      {"00:00:00.00>CRE A B744 0 0 90 FL300 0\n", "positive speed"},
      {"00:00:00.00>CRE A B744 95 0 90 FL300 250\n", "latitude 95 is out of range"},
      {cre + "00:00:00.00>CRE a B744 1 1 90 FL300 250\n",
       "f.scn:2: CRE: aircraft 'A' already exists (line 1)"},
      {cre + "00:00:10.00>HDG A 100\n", "f.scn:2: a command at t = 10 s"},
      {cre + "00:00:00.00>HDG A 100M\n", "is magnetic"},
      {cre + "00:00:00.00>CRE B B744 1 1 90 FL310 250\n", "f.scn:2: B flies at 31000 ft"},
      {cre + "00:00:00.00>ADDWPT A 1 1\n00:00:00.00>ADDWPT A 2 2\n",
       "f.scn:3: ADDWPT: A already has a waypoint (line 2)"},
      {cre + "00:00:00.00>ADDWPT A SPY\n", "ADDWPT: 'SPY' names a waypoint, airport or navaid"},
      {cre + "00:00:00.00>A DEST EHAM\n", "f.scn:2: DEST: 'EHAM' names a waypoint"},
      {cre + "00:00:00.00>ADDWPT A SPY SUGOL\n", "'SPY' is not a latitude (a named waypoint"},
      {cre + "00:00:00.00>ADDWPT A 1 1 FL200\n", "ADDWPT takes 3 arguments, not 4"},
      {cre + "00:00:00.00>SPD B 250\n", "SPD: no aircraft 'B' created before"},
      {cre + "CRE B B744 1 1 90 FL300 250\n",
       "f.scn:2: 'CRE B B744 1 1 90 FL300 250' is not a command line"},
      {cre + "0:0:0>OP\n", "shorter than 10 characters"},
      {cre + "xx:00:00.00>OP\n", "is not a time"},
      {cre + "00:00:00.00>SYN SIMPLE\n", "SYN takes 2 arguments, not 1"},
      {cre + "00:00:00.00>SYN MATRIX 4\n", "skysep reads SYN SUPER n only"},
      {cre + "00:00:00.00>SYN SUPER 0\n", "n must be a whole number in [1, 1000]"},
      {cre + "00:00:00.00>ZONER 5 A\n", "a protected zone per aircraft"},
      {cre + "00:00:00.00>POLY AIRSPACE 0 0 1 1\n", "at least 3 LAT,LON vertices"},
      {cre + "00:00:00.00>IC other.scn\n", "IC: a command skysep cannot represent"},
      {"# only a comment\n", "f.scn:1: no aircraft"},
      {"# skysep-origin: 0\n" + cre, "f.scn:1: '# skysep-origin:' needs LAT,LON"},
      {cre + "00:00:00.00>ECHO " + std::string(70000, 'x') + "\n",
       "f.scn:2: the line is 70017 bytes, over the limit of 65536"},
  };
  for (const Case& c : cases) {
    const std::string msg = ErrorOf([&] { ParseScn(c.text, "f.scn"); }, ErrorCode::kParse);
    EXPECT_TRUE(Has(msg, c.expect)) << "expected '" << c.expect << "' in: " << msg;
  }
}

// A 20 MB line is refused at the line limit without being held as a command.
TEST(ScnTest, RefusesATwentyMegabyteLine) {
  std::string text = "00:00:00.00>CRE A B744 0 0 90 FL300 250\n00:00:00.00>ECHO ";
  text.append(20u << 20, 'y');
  const std::string msg = ErrorOf([&] { ParseScn(text, "big.scn"); }, ErrorCode::kParse);
  EXPECT_TRUE(Has(msg, "big.scn:2: the line is 20971537 bytes")) << msg;
}

TEST(ScnTest, MoreAircraftThanTheLimitAreRefused) {
  std::string text;
  for (int i = 0; i < 4; ++i) {
    text += "00:00:00.00>CRE A" + std::to_string(i) + " B744 0 " + std::to_string(i) +
            " 90 FL300 250\n";
  }
  ImportOptions o;
  o.max_aircraft = 3;
  EXPECT_TRUE(Has(ErrorOf([&] { ParseScn(text, "f.scn", o); }, ErrorCode::kParse),
                  "f.scn:4: more than 3 aircraft"));
}

}  // namespace
}  // namespace skysep::bluesky
