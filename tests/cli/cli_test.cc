// Runs the real `skysep` binary as a user would.
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "tests/integration/test_domains.h"
#include "tests/testing/util.h"

namespace {

using skysep::testing::CommandResult;

CommandResult RunSkysep(const std::string& args) {
  return skysep::testing::RunCommand(std::string(SKYSEP_BINARY) + " " + args);
}

std::vector<std::string> Split(const std::string& s, char sep) {
  std::vector<std::string> out(1);
  for (const char c : s) {
    if (c == sep) {
      out.emplace_back();
    } else {
      out.back() += c;
    }
  }
  return out;
}

TEST(CliTest, HelpListsEverySubcommand) {
  const CommandResult r = RunSkysep("--help");
  EXPECT_EQ(r.exit_code, 0);
  for (const char* sub :
       {"config", "train", "actor", "replay", "learner", "monitor", "eval", "sweep", "render",
        "experiment", "report", "scenarios", "stress", "frontier"}) {
    EXPECT_NE(r.output.find(std::string("\n  ") + sub), std::string::npos) << sub << r.output;
  }
}

TEST(CliTest, VersionNamesTheStack) {
  const CommandResult r = RunSkysep("--version");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  // The commit it was built from: 40 hex digits (with -dirty for uncommitted changes), or
  // "unknown" outside a git checkout.
  const size_t at = r.output.find("skysep 0.1.0 (commit ");
  ASSERT_NE(at, std::string::npos) << r.output;
  const std::string commit = r.output.substr(at + 21, r.output.find(';', at) - at - 21);
  const bool hex = commit.size() >= 40 && commit.find_first_not_of("0123456789abcdef") >= 40 &&
                   (commit.size() == 40 || commit.substr(40) == "-dirty");
  EXPECT_TRUE(hex || commit == "unknown") << commit;
  EXPECT_NE(r.output.find("LibTorch 1.13"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("learner precision auto: "), std::string::npos) << r.output;
}

TEST(CliTest, PrecisionIsAConfigField) {
  const CommandResult r = RunSkysep("config --set learner.precision=bf16");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("precision: BF16"), std::string::npos) << r.output;
  const CommandResult bad = RunSkysep("config --set learner.precision=fp16");
  EXPECT_EQ(bad.exit_code, 2) << bad.output;
  EXPECT_NE(bad.output.find("'fp16' is not one of AUTO, FP32, BF16"), std::string::npos)
      << bad.output;
}

TEST(CliTest, BenchJsonHasUpdatesGemmAndProtocolHours) {
  const CommandResult r = RunSkysep(
      "bench --architectures rel-fnn --batch-mode agent_rows --precision fp32 --iterations 1 "
      "--min-seconds 0 "
      "--threads 1 --json --log-level warn");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* key :
       {"\"updates\": [{\"architecture\": \"rel-fnn\", \"batch_mode\": \"agent_rows\", "
        "\"precision\": \"fp32\", \"threads\": 1",
        "\"gemm_gflops\": {\"fp32\": ", "\"protocol_hours\": {\"reduced\": {\"rel-fnn\": ",
        "\"sim_agent_steps_per_s\": ", "\"actor_step_ms\": {\"rel-fnn\": "}) {
    EXPECT_NE(r.output.find(key), std::string::npos) << key << "\n" << r.output;
  }
  // The paper protocol batches joint steps, which this run did not measure: no estimate.
  EXPECT_NE(r.output.find("\"paper\": {}"), std::string::npos) << r.output;
}

TEST(CliTest, BenchEstimatesAtThePrecisionTheConfigRuns) {
  const CommandResult r = RunSkysep(
      "bench --architectures rel-fnn --batch-mode agent_rows --precision fp32,bf16 --iterations 1 "
      "--min-seconds 0 --threads 1 --json --log-level warn --set learner.precision=fp32");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("\"protocol_precision\": \"fp32\""), std::string::npos) << r.output;
}

TEST(CliTest, BenchRefusesAnUnknownArchitecture) {
  const CommandResult r = RunSkysep("bench --architectures rel-fnn,big-cnn");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("big-cnn"), std::string::npos) << r.output;
}

TEST(CliTest, ReportOfADirectoryWithoutRunsIsAUsageError) {
  const CommandResult r = RunSkysep("report /tmp --out /tmp/skysep_cli_report_unused");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("'/tmp' holds no run"), std::string::npos) << r.output;
}

TEST(CliTest, ExperimentRefusesAnUnknownMethod) {
  const CommandResult r =
      RunSkysep("experiment --methods rel-fnn,big-cnn --out /tmp/skysep_cli_exp_unused");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("'big-cnn' is not one of"), std::string::npos) << r.output;
}

// A run's credentials are made wherever run.out_dir points, relative paths included (the
// default, runs/, is one).
TEST(CliTest, RunCredentialsAreMadeUnderARelativeOutDir) {
  namespace fs = std::filesystem;
  const fs::path cwd =
      fs::path(::testing::TempDir()) / ("skysep_cli_rel_" + std::to_string(::getpid()));
  fs::remove_all(cwd);
  fs::create_directories(cwd);
  const CommandResult r = skysep::testing::RunCommand(
      "cd " + cwd.string() + " && " + SKYSEP_BINARY +
      " monitor --run r1 --duration 1 --set run.out_dir=rel" +
      " --set transport.domain_id=" + std::to_string(skysep::testing::kDomainCliCredentials));
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(fs::exists(cwd / "rel" / "r1" / "security" / "complete")) << r.output;
  EXPECT_TRUE(fs::exists(cwd / "rel" / "r1" / "security" / "monitor.key")) << r.output;
  fs::remove_all(cwd);
}

// Credentials another user could have planted (a security directory others can write) are
// refused; a monitor uses a run's credentials as they are, never remaking them, even when its
// transport.security differs (remaking them would cut a live run's processes off each other).
TEST(CliTest, PlantableCredentialsAreRefusedAndAMonitorNeverRemakesThem) {
  namespace fs = std::filesystem;
  const fs::path out =
      fs::path(::testing::TempDir()) / ("skysep_cli_plant_" + std::to_string(::getpid()));
  fs::remove_all(out);
  const std::string base =
      std::string(SKYSEP_BINARY) +
      " monitor --run r2 --duration 1 --set run.out_dir=" + out.string() +
      " --set transport.domain_id=" + std::to_string(skysep::testing::kDomainCliCredentials);
  CommandResult r = skysep::testing::RunCommand(base + " --set transport.security=encrypt");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const fs::path ca = out / "r2" / "security" / "ca.pem";
  const auto made = fs::last_write_time(ca);
  r = skysep::testing::RunCommand(base);  // sign: another protection
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(fs::last_write_time(ca), made) << "the monitor remade the run's CA";
  fs::permissions(out / "r2" / "security", fs::perms::all);  // drwxrwxrwx
  r = skysep::testing::RunCommand(base);
  EXPECT_NE(r.exit_code, 0) << r.output;
  EXPECT_NE(
      r.output.find("can be written by other users: credentials there could have been planted"),
      std::string::npos)
      << r.output;
  fs::remove_all(out);
}

// A DDS configuration that is a device or a FIFO is refused before it is read (it could fill
// memory or block forever).
TEST(CliTest, ADdsConfigThatIsNotARegularFileIsRefused) {
  const std::string fifo = ::testing::TempDir() + "skysep_cli_fifo_" + std::to_string(::getpid());
  ::unlink(fifo.c_str());
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  for (const std::string& file : {std::string("/dev/zero"), fifo}) {
    const CommandResult r = skysep::testing::RunCommand(
        std::string(SKYSEP_BINARY) + " monitor --run r3 --duration 1 --set transport.security=off" +
            " --set transport.dds_config_file=" + file +
            " --set transport.domain_id=" + std::to_string(skysep::testing::kDomainCliCredentials),
        /*timeout_s=*/30);
    EXPECT_EQ(r.exit_code, 2) << file << ": " << r.output;
    EXPECT_NE(r.output.find("transport.dds_config_file = '" + file + "': not a regular file"),
              std::string::npos)
        << r.output;
    // --config likewise (it took 6.3 GB of /dev/zero before failing, and blocked on a FIFO).
    const CommandResult c =
        skysep::testing::RunCommand(std::string(SKYSEP_BINARY) + " config --config " + file,
                                    /*timeout_s=*/30);
    EXPECT_EQ(c.exit_code, 2) << file << ": " << c.output;
    EXPECT_NE(c.output.find("config file '" + file + "': not a regular file"), std::string::npos)
        << c.output;
  }
  ::unlink(fifo.c_str());
}

// --resume of a run that has no checkpoint says why: no such run, or one killed before its
// first checkpoint (then there is nothing to resume from).
TEST(CliTest, ResumeWithoutACheckpointSaysWhy) {
  namespace fs = std::filesystem;
  const fs::path out =
      fs::path(::testing::TempDir()) / ("skysep_cli_noresume_" + std::to_string(::getpid()));
  fs::remove_all(out);
  const std::string cmd =
      "train --transport inproc --resume --run-id r4 --set run.out_dir=" + out.string();
  CommandResult r = RunSkysep(cmd);
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("--resume: no run at '" + out.string() + "/r4'"), std::string::npos)
      << r.output;
  fs::create_directories(out / "r4");
  std::ofstream(out / "r4" / "episodes.csv") << "episode\n";
  r = RunSkysep(cmd);
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("it stopped before its first checkpoint"), std::string::npos) << r.output;
  fs::remove_all(out);
}

// A flag that would have no effect is refused, not ignored.
TEST(CliTest, ActorsWithTheInProcessTransportAreAUsageError) {
  const CommandResult r = RunSkysep(
      "train --transport inproc --actors 2 --episodes 1 --run-id x "
      "--set run.out_dir=/tmp/skysep_cli_actors_unused");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("--actors = 2: only --transport dds starts actor processes"),
            std::string::npos)
      << r.output;
  const CommandResult e = RunSkysep(
      "experiment --transport inproc --actors 2 --seeds 1,2 "
      "--out /tmp/skysep_cli_exp_unused");
  EXPECT_EQ(e.exit_code, 2) << e.output;
  EXPECT_NE(e.output.find("--actors = 2"), std::string::npos) << e.output;
  EXPECT_EQ(e.output.find("Could not convert"), std::string::npos) << "--seeds 1,2: " << e.output;
}

TEST(CliTest, ConfigPrintsEffectiveValues) {
  const CommandResult r = RunSkysep("config --set learner.batch_size=512 --set env.profile=atcenv");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("batch_size: 512"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("profile: ATCENV"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("capacity_transitions: 20000000"), std::string::npos) << r.output;
}

TEST(CliTest, BadOverrideExitsWithUsageError) {
  const CommandResult r = RunSkysep("config --set learner.batch_size=abc");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("--set learner.batch_size=abc: 'abc' is not a 32-bit integer"),
            std::string::npos)
      << r.output;
}

TEST(CliTest, InvalidValueExitsWithUsageError) {
  const CommandResult r = RunSkysep("config --set learner.batch_size=0");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("learner.batch_size = 0"), std::string::npos) << r.output;
}

TEST(CliTest, NoSubcommandIsAUsageError) {
  const CommandResult r = RunSkysep("");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("subcommand"), std::string::npos) << r.output;
}

TEST(CliTest, EvalPairsPoliciesOnOneScenarioSet) {
  const CommandResult r = RunSkysep(
      "eval --policy mvp,no-drift --policy mvp --episodes 12 --aircraft 6 --json --log-level warn");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* key :
       {"{\"scenarios\": {\"seed\": 1, \"episodes\": 12, \"profile\": \"paper\", "
        "\"aircraft\": 6,",
        "\"policies\": [{\"policy\": \"mvp\"", "{\"policy\": \"no-drift\"",
        "\"los_per_aircraft_hour\": ", "\"min_separation_p5_frac\": ", "\"intrusion_free_share\": ",
        "\"extra_path_pct\": ", "\"heading_change_deg\": ", "\"speed_change_mps\": ",
        "{\"policy\": \"no-drift\", \"against\": \"mvp\", \"measure\": \"intrusions\", "
        "\"mean_diff\": "}) {
    EXPECT_NE(r.output.find(key), std::string::npos) << key << "\n" << r.output;
  }
  // MVP against itself on the same scenarios: every difference is exactly 0, interval [0, 0].
  for (const char* m : {"reward", "intrusions", "los_per_aircraft_hour", "extra_path_pct"}) {
    const std::string self =
        std::string("{\"policy\": \"mvp\", \"against\": \"mvp\", \"measure\": \"") + m +
        "\", \"mean_diff\": 0, \"ci95\": [0, 0]}";
    EXPECT_NE(r.output.find(self), std::string::npos) << self << "\n" << r.output;
  }
  // No-drift never turns or changes speed.
  EXPECT_NE(r.output.find("\"heading_change_deg\": 0, \"heading_change_deg_sem\": 0, "
                          "\"speed_change_mps\": 0,"),
            std::string::npos)
      << r.output;
}

TEST(CliTest, EvalListsEveryScenarioOfEveryPolicy) {
  const std::string csv =
      ::testing::TempDir() + "skysep_scenarios_" + std::to_string(::getpid()) + ".csv";
  const CommandResult r = RunSkysep(
      "eval --policy mvp,no-drift --episodes 4 --aircraft 5 --json --per-episode "
      "--scenarios-csv " +
      csv + " --log-level warn");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  size_t episodes = 0;
  for (size_t at = r.output.find("{\"aircraft\": 5, \"steps\": 150, \"reward\": ");
       at != std::string::npos;
       at = r.output.find("{\"aircraft\": 5, \"steps\": 150, \"reward\": ", at + 1)) {
    ++episodes;
  }
  EXPECT_EQ(episodes, 8u) << r.output;  // 4 scenarios x 2 policies
  EXPECT_NE(r.output.find("\"per_episode\": [{"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("\"los_events\": "), std::string::npos) << r.output;
  const std::string rows = skysep::testing::ReadFile(csv);
  EXPECT_EQ(
      rows.rfind(
          "scenario,policy,reward,intrusions,drift_deg,los_per_aircraft_hour,min_separation_frac,"
          "intrusion_free_share,extra_path_pct,heading_change_deg,speed_change_mps,aircraft,"
          "los_events,min_separation_m\n",
          0),
      0u)
      << rows;
  EXPECT_EQ(std::count(rows.begin(), rows.end(), '\n'), 9) << rows;
  EXPECT_NE(rows.find("\n0,mvp,"), std::string::npos) << rows;
  EXPECT_NE(rows.find("\n3,no-drift,"), std::string::npos) << rows;
  std::filesystem::remove(csv);
  const CommandResult plain =
      RunSkysep("eval --policy mvp --episodes 1 --per-episode --log-level warn");
  EXPECT_EQ(plain.exit_code, 2) << plain.output;
  EXPECT_NE(plain.output.find("--per-episode: needs --json"), std::string::npos) << plain.output;
}

TEST(CliTest, TuneMvpRanksEveryCandidateOnTheValidationSet) {
  const std::string out = ::testing::TempDir() + "skysep_tune_" + std::to_string(::getpid());
  const CommandResult r = RunSkysep(
      "tune-mvp --lookahead 120,300 --margin 1,1.1 --episodes 3 --aircraft 8 "
      "--out " +
      out + " --log-level warn");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("validation set: seed 2000, 3 scenarios"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("\nbest: mvp"), std::string::npos) << r.output;
  const std::string csv = skysep::testing::ReadFile(out + "/tune.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 7) << csv;  // header, mvp, mvp:bluesky, 2 x 2
  for (const char* name : {",mvp,", ",mvp:bluesky,", ",mvp:120:1,", ",mvp:300:1.1,"}) {
    EXPECT_NE(csv.find(name), std::string::npos) << name << "\n" << csv;
  }
  EXPECT_EQ(csv.find("\n1,"), csv.find('\n')) << csv;  // ranked from 1
  // The authors' MVP against itself differs by exactly 0.
  EXPECT_NE(csv.find(",mvp,"), std::string::npos);
  const size_t row = csv.find(",mvp,");
  const std::string mvp_row = csv.substr(row, csv.find('\n', row) - row);
  EXPECT_NE(mvp_row.find(",0,0,0,"), std::string::npos) << mvp_row;
  EXPECT_EQ(skysep::testing::ReadFile(out + "/tuned.csv")
                .rfind("aircraft,area_km2,policy,los_per_aircraft_hour,episodes,seed\n8,4000,", 0),
            0u);  // 8 aircraft at the default density: 4,000 km^2
  std::filesystem::remove_all(out);
  // Several counts: each tuned on its own, its tables under n<N>/, one tuned.csv row per count.
  const CommandResult two =
      RunSkysep("tune-mvp --lookahead 120,300 --margin 1,1.1 --aircraft 6,8 --episodes 3,2 --out " +
                out + " --log-level warn");
  ASSERT_EQ(two.exit_code, 0) << two.output;
  EXPECT_NE(two.output.find("validation set: seed 2000, 2 scenarios, paper profile, 8 aircraft"),
            std::string::npos)
      << two.output;
  for (const char* f : {"/n6/tune.md", "/n8/tune.csv"}) {
    EXPECT_TRUE(std::filesystem::exists(out + f)) << f;
  }
  const std::string tuned = skysep::testing::ReadFile(out + "/tuned.csv");
  EXPECT_EQ(std::count(tuned.begin(), tuned.end(), '\n'), 3) << tuned;
  EXPECT_NE(tuned.find("\n6,3000,mvp"), std::string::npos) << tuned;
  const CommandResult counts = RunSkysep("tune-mvp --aircraft 6,8 --episodes 1,2,3");
  EXPECT_EQ(counts.exit_code, 2) << counts.output;
  EXPECT_NE(counts.output.find("--episodes: 3 values for 2 aircraft counts"), std::string::npos)
      << counts.output;
  std::filesystem::remove_all(out);
  const CommandResult bad = RunSkysep("tune-mvp --margin 0.9 --episodes 1");
  EXPECT_NE(bad.exit_code, 0) << bad.output;
}

TEST(CliTest, EvalTableNamesTheScenarioSetAndTheInterval) {
  const CommandResult r = RunSkysep(
      "eval --policy no-drift,mvp:120 --episodes 5 --aircraft 4 --seed 7 --log-level warn");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("scenario set: seed 7, 5 scenarios, paper profile, 4 aircraft"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("P2 = mvp:120"), std::string::npos) << r.output;
  const CommandResult named =
      RunSkysep("eval --policy still=no-drift --episodes 2 --aircraft 4 --log-level warn");
  ASSERT_EQ(named.exit_code, 0) << named.output;
  EXPECT_NE(named.output.find("policy still\n"), std::string::npos) << named.output;
  EXPECT_NE(r.output.find("95 % paired t interval"), std::string::npos) << r.output;
  const CommandResult bad = RunSkysep("eval --policy mvp:soon --episodes 1 --log-level warn");
  EXPECT_NE(bad.exit_code, 0);
  EXPECT_NE(bad.output.find("'mvp:soon': the MVP look-ahead must be a number of seconds"),
            std::string::npos)
      << bad.output;
}

TEST(CliTest, EvalValidatesOnlyTheSectionsItUses) {
  // 40 aircraft break a training rule (replay.min_size_transitions >= batch x 40 in joint-step
  // batches) that evaluation has nothing to do with.
  // A run's config file holds every section; eval reads the ones it uses.
  const std::string cfg = ::testing::TempDir() + "/eval_sections.txtpb";
  std::ofstream(cfg) << "learner { batch_mode: JOINT_STEPS }\n";
  const CommandResult r = RunSkysep("eval --policy mvp --episodes 1 --aircraft 40 --config " + cfg +
                                    " --log-level warn");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  // An override of a section it does not read would have no effect: refused.
  const CommandResult unused = RunSkysep("eval --policy mvp --episodes 1 --set learner.hidden=64");
  EXPECT_EQ(unused.exit_code, 2) << unused.output;
  EXPECT_NE(
      unused.output.find("--set learner.hidden=64: `eval` reads only the run, runtime and env "
                         "sections"),
      std::string::npos)
      << unused.output;
  const CommandResult train =
      RunSkysep("config --set env.num_aircraft=40 --set learner.batch_mode=joint_steps");
  EXPECT_NE(train.exit_code, 0);
  EXPECT_NE(train.output.find("replay.min_size_transitions"), std::string::npos) << train.output;
  // An env rule still holds.
  const CommandResult env =
      RunSkysep("eval --policy mvp --episodes 1 --set env.episode_steps=0 --log-level warn");
  EXPECT_NE(env.exit_code, 0);
  EXPECT_NE(env.output.find("env.episode_steps"), std::string::npos) << env.output;
}

TEST(CliTest, SweepOnATinyGridWritesCsvMarkdownAndPlots) {
  const std::string out = ::testing::TempDir() + "skysep_sweep_" + std::to_string(::getpid());
  const CommandResult r =
      RunSkysep("sweep --policy no-drift,mvp --aircraft 3,6 --density 0.5,2 --episodes 3 --out " +
                out + " --log-level warn");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string csv = skysep::testing::ReadFile(out + "/sweep.csv");
  EXPECT_EQ(
      csv.rfind("kind,aircraft,density_rel,aircraft_per_10k_km2,area_km2,policy,episodes,reward,",
                0),
      0u)
      << csv;
  // 2 aircraft counts + 2 densities, 2 policies each: 8 rows after the header.
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 9) << csv;
  EXPECT_NE(csv.find("\naircraft,3,1,20,1500,mvp,3,"), std::string::npos)
      << csv;  // 3 / 20 x 10,000 km^2
  EXPECT_NE(csv.find("\ndensity,20,2,40,5000,no-drift,3,"), std::string::npos) << csv;
  // Per pair-hour = per aircraft-hour x 2 / (N - 1), row by row.
  const auto lines = Split(csv, '\n');
  const auto header = Split(lines[0], ',');
  const auto col = [&](const std::string& name) {
    return static_cast<size_t>(std::find(header.begin(), header.end(), name) - header.begin());
  };
  ASSERT_LT(col("los_per_pair_hour_ci_high"), header.size()) << lines[0];
  int rows_with_los = 0;
  for (size_t l = 1; l < lines.size(); ++l) {
    if (lines[l].empty()) continue;
    const auto f = Split(lines[l], ',');
    const double n = std::stod(f[col("aircraft")]), ac = std::stod(f[col("los_per_aircraft_hour")]);
    EXPECT_NEAR(std::stod(f[col("los_per_pair_hour")]), ac * 2 / (n - 1), 1e-5 * ac + 1e-12)
        << lines[l];
    rows_with_los += ac > 0;
  }
  EXPECT_GT(rows_with_los, 0);
  const std::string md = skysep::testing::ReadFile(out + "/sweep.md");
  EXPECT_NE(md.find("LoS / pair-hour"), std::string::npos) << md;
  EXPECT_NE(md.find("## Aircraft count at the base density"), std::string::npos) << md;
  EXPECT_NE(md.find("## Density at the base count"), std::string::npos) << md;
  for (const char* png : {"/sweep_aircraft.png", "/sweep_density.png"}) {
    const std::string bytes = skysep::testing::ReadFile(out + png);
    ASSERT_GT(bytes.size(), 8u) << png;
    EXPECT_EQ(bytes.substr(1, 3), "PNG") << png;
  }
  const CommandResult one = RunSkysep("sweep --policy mvp --aircraft 1 --episodes 1 --out " + out);
  EXPECT_EQ(one.exit_code, 2) << one.output;  // a pair needs 2 aircraft
  std::filesystem::remove_all(out);
}

TEST(CliTest, StressWritesItsTablesRowsAndFigure) {
  const std::string out = ::testing::TempDir() + "skysep_stress_" + std::to_string(::getpid());
  const CommandResult bad =
      RunSkysep("stress --policy mvp --conditions nominal,delay:0 --out " + out);
  EXPECT_EQ(bad.exit_code, 2) << bad.output;
  EXPECT_NE(bad.output.find("--conditions: 'delay:0': STEPS must be a whole number in [1, 20]"),
            std::string::npos)
      << bad.output;
  EXPECT_FALSE(std::filesystem::exists(out));
  const CommandResult r = RunSkysep(
      "stress --policy mvp,no-drift --conditions nominal,noise:0.1,super:6 --episodes 3 "
      "--aircraft 5 --out " +
      out + " --log-level warn");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string md = skysep::testing::ReadFile(out + "/stress.md");
  for (const char* want : {"## nominal", "## noise:0.1", "## super:6", "vs mvp (95 % paired t)",
                           "NMAC: pairs closer than 150 m", "3 generated scenarios from"}) {
    EXPECT_NE(md.find(want), std::string::npos) << want << "\n" << md;
  }
  const std::string rows = skysep::testing::ReadFile(out + "/stress_rows.csv");
  EXPECT_EQ(std::count(rows.begin(), rows.end(), '\n'), 1 + 3 * 2 * 3) << rows;
  EXPECT_NE(rows.find("\nsuper:6,0,no-drift,6,15,"), std::string::npos) << rows;  // 6 choose 2
  const std::string png = skysep::testing::ReadFile(out + "/stress.png");
  ASSERT_GT(png.size(), 8u);
  EXPECT_EQ(png.substr(1, 3), "PNG");
  std::filesystem::remove_all(out);
}

TEST(CliTest, FrontierReadsTunedMvpsAndWritesItsTablesAndFigures) {
  const std::string out = ::testing::TempDir() + "skysep_frontier_" + std::to_string(::getpid());
  const CommandResult tune =
      RunSkysep("tune-mvp --lookahead 120,300 --margin 1,1.1 --aircraft 4,6 --episodes 3 --out " +
                out + "/tuned --log-level warn");
  ASSERT_EQ(tune.exit_code, 0) << tune.output;
  const std::string tuned = out + "/tuned/tuned.csv";
  const CommandResult none = RunSkysep("frontier --aircraft 4 --out " + out + "/f");
  EXPECT_NE(none.exit_code, 0);
  EXPECT_NE(none.output.find("--tuned-mvp is required"), std::string::npos) << none.output;
  const CommandResult own =
      RunSkysep("frontier --tuned-mvp " + tuned + " --aircraft 4 --seed 2000 --out " + out + "/f");
  EXPECT_EQ(own.exit_code, 2) << own.output;
  EXPECT_NE(own.output.find("was tuned on these scenarios (seed 2000)"), std::string::npos)
      << own.output;
  const CommandResult r = RunSkysep("frontier --tuned-mvp " + tuned +
                                    " --aircraft 4,6 --episodes 3 --lookahead 120,300 "
                                    "--margin 1,1.1 --policy no-drift,shield:no-drift:300 --out " +
                                    out + "/f --log-level warn");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string md = skysep::testing::ReadFile(out + "/f/frontier.md");
  for (const char* want : {"## 4 aircraft", "## 6 aircraft", "| no-drift |",
                           "| shield:no-drift:300 |", "the shield overrode", "MVP's frontier"}) {
    EXPECT_NE(md.find(want), std::string::npos) << want << "\n" << md;
  }
  for (const char* png : {"/f/frontier_N4.png", "/f/frontier_N6.png"}) {
    EXPECT_EQ(skysep::testing::ReadFile(out + png).substr(1, 3), "PNG") << png;
  }
  std::filesystem::remove_all(out);
}

TEST(CliTest, EveryArchitectureEvaluatesAtAnyAircraftCount) {
  // Trained on 4 aircraft; evaluated with 2 (fewer than the FNNs' 3 neighbours) and 12.
  const std::string out = ::testing::TempDir() + "skysep_anyn_" + std::to_string(::getpid());
  for (const char* arch : {"abs-fnn", "rel-fnn", "abs-transformer", "rel-transformer"}) {
    const CommandResult t = RunSkysep(
        std::string("train --transport inproc --architecture ") + arch + " --run-id " + arch +
        " --episodes 3 --set run.out_dir=" + out +
        " --set env.num_aircraft=4 --set env.episode_steps=10 --set actor.num_envs=2"
        " --set learner.batch_mode=agent_rows --set learner.batch_size=32 --set learner.hidden=16"
        " --set learner.update_every_env_steps=4 --set replay.min_size_transitions=64 --log-level "
        "warn");
    ASSERT_EQ(t.exit_code, 0) << arch << "\n" << t.output;
    if (std::string(arch) == "rel-fnn") {
      // Its own training scenarios (run.seed 1, envs 0 and 1: streams 1 and 2) are refused.
      for (const char* seed : {"", " --seed 2"}) {
        const CommandResult own = RunSkysep("eval --policy checkpoint:" + out + "/" + arch +
                                            " --episodes 2 --log-level warn" + seed);
        EXPECT_EQ(own.exit_code, 2) << own.output;
        EXPECT_NE(own.output.find("are those checkpoint:"), std::string::npos) << own.output;
        EXPECT_NE(own.output.find("--seed 1000 (the held-out set)"), std::string::npos)
            << own.output;
      }
      const CommandResult other = RunSkysep("eval --policy checkpoint:" + out + "/" + arch +
                                            " --episodes 1 --seed 3 --log-level warn");
      EXPECT_EQ(other.exit_code, 0) << other.output;  // stream 3: no env of it trained there
    }
    for (int n : {2, 12}) {
      const CommandResult e =
          RunSkysep("eval --policy checkpoint:" + out + "/" + arch + " --aircraft " +
                    std::to_string(n) + " --episodes 2 --seed 1000 --json --log-level warn");
      ASSERT_EQ(e.exit_code, 0) << arch << " at " << n << "\n" << e.output;
      EXPECT_NE(e.output.find("\"aircraft\": " + std::to_string(n) + ","), std::string::npos)
          << e.output;
      EXPECT_EQ(e.output.find("null, \"reward_sem\""), std::string::npos)
          << e.output;  // a finite reward
    }
  }
  // render draws a trained policy's trajectories too.
  const CommandResult r = RunSkysep("render --policy checkpoint:" + out +
                                    "/rel-fnn --steps 5 --out " + out + "/t.png --log-level warn");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(skysep::testing::ReadFile(out + "/t.png").substr(1, 3), "PNG");
  std::filesystem::remove_all(out);
}

TEST(CliTest, TrainsAndEvaluatesOnMixedTraffic) {
  const std::string out = ::testing::TempDir() + "skysep_mixed_" + std::to_string(::getpid());
  const std::string range = " --set env.num_aircraft_min=2 --set env.num_aircraft_max=7";
  const CommandResult t = RunSkysep(
      "train --transport inproc --architecture rel-transformer --run-id mixed --episodes 4 --set "
      "run.out_dir=" +
      out + range +
      " --set env.episode_steps=10 --set actor.num_envs=2 --set learner.batch_mode=agent_rows"
      " --set learner.batch_size=32 --set learner.hidden=16 --set learner.update_every_env_steps=2"
      " --set replay.min_size_transitions=40 --log-level warn");
  ASSERT_EQ(t.exit_code, 0) << t.output;
  const CommandResult e = RunSkysep("eval --policy mvp,checkpoint:" + out +
                                    "/mixed --episodes 6 --seed 1000 --log-level warn");
  ASSERT_EQ(e.exit_code, 0) << e.output;  // the checkpoint's env: the same range
  EXPECT_NE(e.output.find("2 to 7 (uniform per scenario) aircraft"), std::string::npos) << e.output;
  const CommandResult fixed =
      RunSkysep("eval --policy checkpoint:" + out +
                "/mixed --aircraft 5 --episodes 2 --seed 1000 --log-level warn");
  ASSERT_EQ(fixed.exit_code, 0) << fixed.output;
  EXPECT_NE(fixed.output.find(", 5 aircraft, "), std::string::npos) << fixed.output;
  const CommandResult sweep = RunSkysep("sweep --policy checkpoint:" + out +
                                        "/mixed --aircraft 3 --episodes 1 --seed 1000 --out " +
                                        out + "/sweep --log-level warn");
  EXPECT_EQ(sweep.exit_code, 0) << sweep.output;
  const CommandResult half = RunSkysep("config --set env.num_aircraft_max=7");
  EXPECT_NE(half.exit_code, 0);
  EXPECT_NE(half.output.find("env.num_aircraft_max = 7: needs its partner"), std::string::npos)
      << half.output;
  std::filesystem::remove_all(out);
}

}  // namespace

// learner.algorithm = sac_value trains, checkpoints and evaluates like the default; a resume
// that asks for the other algorithm is refused, naming both.
// The published code's set: sac_value with atcenv networks, on the atcenv profile.
TEST(CliTest, TheValueNetworkSacTrainsAndAResumeMustKeepTheAlgorithmAndNetworks) {
  const std::string out = ::testing::TempDir() + "skysep_sacv_" + std::to_string(::getpid());
  const std::string small =
      " --set run.out_dir=" + out +
      " --set env.num_aircraft=4 --set env.episode_steps=10 --set actor.num_envs=2"
      " --set learner.batch_mode=agent_rows --set learner.batch_size=32 --set learner.hidden=16"
      " --set learner.update_every_env_steps=4 --set replay.min_size_transitions=64 --log-level "
      "warn"
      " --set env.profile=atcenv";
  const std::string published = " --set learner.algorithm=sac_value --set learner.networks=atcenv";
  const CommandResult t = RunSkysep(
      "train --transport inproc --architecture rel-transformer --run-id v "
      "--episodes 3" +
      published + small);
  ASSERT_EQ(t.exit_code, 0) << t.output;
  const std::string saved = skysep::testing::ReadFile(out + "/v/config.txtpb");
  EXPECT_NE(saved.find("algorithm: SAC_VALUE"), std::string::npos);
  EXPECT_NE(saved.find("networks: ATCENV"), std::string::npos);
  const CommandResult e = RunSkysep("eval --policy checkpoint:" + out +
                                    "/v --episodes 1 --seed 1000 --json --log-level warn");
  EXPECT_EQ(e.exit_code, 0) << e.output;
  const CommandResult more = RunSkysep(
      "train --transport inproc --architecture rel-transformer --run-id v "
      "--resume --episodes 5" +
      published + small);
  EXPECT_EQ(more.exit_code, 0) << more.output;
  const CommandResult clean = RunSkysep(
      "train --transport inproc --architecture rel-transformer --run-id v "
      "--resume --episodes 6 --set learner.algorithm=sac_value" +
      small);
  EXPECT_EQ(clean.exit_code, 2) << clean.output;
  EXPECT_NE(
      clean.output.find("was trained with learner.networks = atcenv; the config asks for clean"),
      std::string::npos)
      << clean.output;
  const CommandResult other = RunSkysep(
      "train --transport inproc --architecture rel-transformer --run-id v "
      "--resume --episodes 6" +
      small);
  EXPECT_EQ(other.exit_code, 2) << other.output;
  EXPECT_NE(other.output.find(
                "was trained with learner.algorithm = SAC_VALUE; the config asks for SAC_TWIN_Q"),
            std::string::npos)
      << other.output;
  std::filesystem::remove_all(out);
}

// BlueSky scenario files out and in, with eval flying them (integrations/bluesky/scn.h).
TEST(CliTest, ScenariosExportImportAndEval) {
  const std::string dir = ::testing::TempDir() + "/skysep_cli_scn";
  std::filesystem::remove_all(dir);
  const CommandResult x =
      RunSkysep("scenarios export --seed 3 --episodes 2 --aircraft 6 --out " + dir);
  ASSERT_EQ(x.exit_code, 0) << x.output;
  EXPECT_NE(x.output.find("wrote 2 scenarios"), std::string::npos) << x.output;
  EXPECT_TRUE(std::filesystem::exists(dir + "/scenario-00001.scn"));
  EXPECT_TRUE(std::filesystem::exists(dir + "/states.csv"));
  // Never over an earlier set.
  const CommandResult again = RunSkysep("scenarios export --episodes 1 --out " + dir);
  EXPECT_EQ(again.exit_code, 2) << again.output;
  EXPECT_NE(again.output.find("must be a new or empty directory"), std::string::npos);
  const CommandResult im = RunSkysep("scenarios import " + dir);
  EXPECT_EQ(im.exit_code, 0) << im.output;
  EXPECT_NE(im.output.find("scenario-00001.scn                  6"), std::string::npos)
      << im.output;
  // eval flies the files as it flies its own set: the same measures.
  const CommandResult own =
      RunSkysep("eval --seed 3 --episodes 2 --aircraft 6 --policy mvp --json");
  const CommandResult flown = RunSkysep("eval --scenarios " + dir + " --policy mvp --json");
  ASSERT_EQ(flown.exit_code, 0) << flown.output;
  EXPECT_NE(flown.output.find("2 imported scenarios from " + dir), std::string::npos);
  const auto field = [](const std::string& out, const std::string& key) {
    const size_t at = out.find("\"" + key + "\": ");
    return at == std::string::npos ? std::string() : out.substr(at, out.find(',', at) - at);
  };
  EXPECT_EQ(field(own.output, "los_per_aircraft_hour"),
            field(flown.output, "los_per_aircraft_hour"));
  EXPECT_FALSE(field(own.output, "los_per_aircraft_hour").empty()) << own.output;
  const CommandResult both = RunSkysep("eval --scenarios " + dir + " --episodes 5");
  EXPECT_EQ(both.exit_code, 2) << both.output;
  const CommandResult origin = RunSkysep("eval --scenarios " + dir + " --origin 95,0");
  EXPECT_EQ(origin.exit_code, 2) << origin.output;
  EXPECT_NE(origin.output.find("--origin = '95,0'"), std::string::npos) << origin.output;
  {
    std::ofstream bad(dir + "/scenario-00002.scn");
    bad << "00:00:00.00>CRE A B744 0 0 90 FL300 250\n00:00:00.00>CRE A B744 1 1 90 FL300 250\n";
  }
  const CommandResult dup = RunSkysep("eval --scenarios " + dir);
  EXPECT_NE(dup.exit_code, 0);
  EXPECT_NE(dup.output.find("scenario-00002.scn:2: CRE: aircraft 'A' already exists (line 1)"),
            std::string::npos)
      << dup.output;
  std::filesystem::remove_all(dir);
}
