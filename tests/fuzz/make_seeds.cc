// Writes the fuzz targets' seed corpora (tests/fuzz/corpus/<target>/): valid inputs of every
// kind, which the fuzzer mutates. Run by tests/fuzz/run.sh --make-seeds; the output is committed.
//   make_seeds DIR
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include <google/protobuf/text_format.h>

#include "common/checkpoint_file.h"
#include "common/config.h"
#include "common/sim/normalization.h"
#include "common/tensor_pack.h"
#include "common/tfevents.h"
#include "proto/wire.pb.h"
#include "replay/scene_buffer.h"
#include "tests/fuzz/fuzz_common.h"

namespace {
using namespace skysep;
namespace fs = std::filesystem;

void Put(const fs::path& dir, const std::string& name, const std::string& bytes) {
  fs::create_directories(dir);
  std::ofstream(dir / name, std::ios::binary | std::ios::trunc) << bytes;
}

pb::StepRecord Record(uint32_t actor, int step, bool final_state) {
  pb::StepRecord r;
  r.set_actor_id(actor);
  r.set_step_index(step);
  r.set_num_aircraft(4);
  for (int i = 0; i < 4; ++i) {
    for (float v : {1000.f * i, -2000.f, 1.5f, 230.f, 5e4f, 5e4f}) r.add_state(v);
    if (!final_state) {
      r.add_action(0.5f);
      r.add_action(-0.25f);
      r.add_reward(-0.1f);
    }
  }
  return r;
}

std::string Wire(char sender, char topic, const google::protobuf::MessageLite& m) {
  return std::string{sender, topic} + m.SerializeAsString();
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: make_seeds DIR\n");
    return 2;
  }
  const fs::path out = argv[1];
  // wire: sender index (learner, replay, actor-0, actor-1, mallory), topic index, payload.
  const fs::path w = out / "fuzz_wire";
  pb::StepBatch steps;
  for (int k = 0; k < 3; ++k) *steps.add_records() = Record(0, k, k == 2);
  Put(w, "steps", Wire(2, 0, steps));
  pb::BatchRequest req;
  req.set_request_id(1);
  req.set_batch_mode(pb::AGENT_ROWS);
  req.set_batch_size(8);
  Put(w, "batch_request", Wire(0, 1, req));
  pb::SampledBatch batch;
  batch.set_batch_mode(pb::AGENT_ROWS);
  for (int k = 0; k < 2; ++k) {
    *batch.add_states() = Record(0, k, false);
    *batch.add_next_states() = Record(0, k + 1, true);
    batch.add_agents(k);
  }
  Put(w, "sampled_batch", Wire(1, 2, batch));
  pb::EpisodeReport ep;
  ep.set_actor_id(1);
  ep.set_env_id(1);
  ep.set_reward(-3.5);
  ep.set_intrusions(2);
  ep.set_drift_deg(12);
  Put(w, "episode", Wire(3, 3, ep));
  pb::Weights weights;
  weights.set_version(40);
  weights.set_blob("SKYSEPWT blob");
  Put(w, "weights", Wire(0, 4, weights));
  pb::RunControl stop;
  stop.set_stop(true);
  Put(w, "control", Wire(0, 5, stop));
  pb::InsertPermit permit;
  permit.set_accepting(true);
  permit.set_inserted_transitions(100);
  Put(w, "permit", Wire(1, 6, permit));
  pb::ReplayStatus rs;
  rs.set_transitions(100);
  rs.set_inserts_per_s(5.5);
  Put(w, "replay_status", Wire(1, 7, rs));
  pb::LearnerStatus ls;
  ls.set_updates(7);
  ls.set_alpha(0.2);
  Put(w, "learner_status", Wire(0, 8, ls));
  pb::ActorStatus as;
  as.set_actor_id(0);
  as.set_num_envs(1);
  as.set_env_steps(300);
  as.set_held_fraction(0.25);
  Put(w, "actor_status", Wire(2, 9, as));
  pb::EpisodeTrajectory tr;
  tr.set_actor_id(0);
  tr.set_num_aircraft(2);
  tr.set_frames(2);
  tr.set_dt_s(5);
  tr.set_separation_m(9260);
  for (float v : {0.f, 0.f, 1e4f, 0.f, 0.f, 1e4f}) tr.add_airspace_xy(v);
  for (int i = 0; i < 4; ++i) tr.add_target_xy(100);
  for (int i = 0; i < 8; ++i) tr.add_xy(50);
  tr.set_conflict(std::string(4, '\0'));
  Put(w, "trajectory", Wire(2, 10, tr));
  pb::StoreRequest sq;
  sq.set_rank(1);
  sq.set_incarnation(7);
  sq.set_id(3);
  sq.set_op(pb::StoreRequest::ADD);
  sq.add_keys("skysep/rank/1/claims");
  sq.set_delta(1);
  Put(w, "store_request", Wire(0, 11, sq));
  pb::StoreReply sr;
  sr.set_rank(1);
  sr.set_incarnation(7);
  sr.set_id(3);
  sr.set_ok(true);
  sr.set_number(1);
  Put(w, "store_reply", Wire(0, 12, sr));

  // config: overrides, "--", a config file.
  const fs::path c = out / "fuzz_config";
  Put(c, "defaults", ConfigToText(DefaultConfig()));
  Put(c, "overrides",
      "learner.batch_size=64\nenv.profile=atcenv\n--\nenv { num_aircraft: 6 }\n"
      "learner { architecture: REL_TRANSFORMER }\n");
  Put(c, "mixed", "env { num_aircraft_min: 5 num_aircraft: 10 }\nrun { episodes: 10 seed: 3 }\n");

  // files: reader index, a byte, the file.
  const fs::path f = out / "fuzz_files";
  replay::SceneBuffer buffer(4000, 4);
  for (int k = 0; k < 3; ++k) {
    const pb::StepRecord r = Record(0, k, k == 2);
    buffer.Insert(wire::ViewOf(r));
  }
  Sections table;
  buffer.Save(&table);
  Put(f, "container", std::string{0, 0} + PackSections("SKYSEPRT", 1, table));
  Put(f, "table", std::string{1, 0} + fuzz::EncodeTableSections(table));
  std::string norm;
  google::protobuf::TextFormat::PrintToString(sim::BuiltinNormStats(pb::PAPER), &norm);
  Put(f, "normstats", std::string{2, 0} + norm);
  Put(f, "episodes",
      std::string{3, 2} +
          "episode,actor,env,policy_version,updates,reward,intrusions,drift_deg\n"
          "1,0,0,0,0,-3,1,5\n2,0,1,0,4,-2.5,0,4\n3,0,0,5,9,-2\n");
  Put(f, "events",
      std::string{4, 0} +
          "episode,event,utc,detail\n12,resume,2026-12-20T10:00:00Z,from the "
          "checkpoint\n12,refill,x,waits\n");
  {
    const std::string tf = (f / "tfevents.tmp").string();
    std::filesystem::remove(tf);
    {
      tfevents::EventWriter ew(tf, 1700000000.0);
      ew.Write({"rollout/ep_rew_mean", 1, -3.5f, 1700000001.0});
    }
    std::ifstream in(tf, std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    Put(f, "tfevents", std::string{5, 0} + bytes);
    std::filesystem::remove(tf);
  }
  {
    const std::string w(24, '\x01'), b(8, '\x02');
    Put(f, "tensors",
        std::string{6, 0} + PackTensors({{{"actor.fc1.weight", DType::kFloat32, {2, 3}}, w},
                                         {{"updates", DType::kInt64, {}}, b}}));
  }
  Put(f, "legacy", std::string{7, 0} + fuzz::LegacyArchive());
  Put(f, "scn",
      std::string{8, 0} +
          "# skysep-origin: 0,0\n00:00:00.00>CRE A,B744,0.1,0.2,90,FL300,280\n"
          "00:00:00.00>CRE B B744 N0.1 W0.2 270T 30000 M0.8; SPD B 250\n"
          "00:00:00.00>ADDWPT A 0.1 3.0\n00:00:00.00>POLY AIRSPACE 0 0 1 0 1 1 \\\n 0 1\n"
          "00:00:00.00>ZONER 5\n00:00:00.00>SYN SUPER 3\n");
  Put(f, "tuned",
      std::string{9, 0} +
          "aircraft,area_km2,policy,los_per_aircraft_hour,episodes,seed\n"
          "20,10000,mvp:3600:1.15,0.3972,200,2000\n100,50000,mvp:600:1.2,0.7184,30,2000\n"
          "1000,500000,mvp,1.2,5,2000\n");
  std::printf("seeds written to %s\n", out.c_str());
  return 0;
}
