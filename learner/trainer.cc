#include "learner/trainer.h"

#include <chrono>
#include <cstring>
#include <filesystem>

#include <fmt/format.h>

#include "common/config.h"
#include "common/error.h"
#include "common/log.h"
#include "common/sim/render.h"
#include "learner/batch.h"
#include "learner/episode_log.h"
#include "replay/table_file.h"

namespace skysep::learner {
namespace {

double NowS() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

std::string TorchRngState() {
  auto gen = at::detail::getDefaultCPUGenerator();
  std::lock_guard<std::mutex> lock(gen.mutex());
  const auto t = gen.get_state();
  return std::string(static_cast<const char*>(t.data_ptr()), static_cast<size_t>(t.numel()));
}

void SetTorchRngState(const std::string& s) {
  auto gen = at::detail::getDefaultCPUGenerator();
  std::lock_guard<std::mutex> lock(gen.mutex());
  auto t = torch::empty({static_cast<int64_t>(s.size())}, torch::kUInt8);
  std::memcpy(t.data_ptr(), s.data(), s.size());
  gen.set_state(t);
}

std::string FormatDuration(double s) {
  if (!(s >= 0) || s > 1e8) return "?";
  const int64_t t = static_cast<int64_t>(s);
  if (t >= 3600) return fmt::format("{}h{:02}m", t / 3600, (t / 60) % 60);
  if (t >= 60) return fmt::format("{}m{:02}s", t / 60, t % 60);
  return fmt::format("{}s", t);
}

// The networks a config asks for must match a checkpoint's exactly.
void CheckSameNetworks(const pb::Config& a, const pb::Config& b, const std::string& path) {
  const auto& la = a.learner();
  const auto& lb = b.learner();
  if (la.architecture() != lb.architecture() || la.hidden() != lb.hidden() ||
      a.env().profile() != b.env().profile()) {
    throw Error(ErrorCode::kInvalidArgument,
                fmt::format("checkpoint '{}' was trained with {} (hidden {}, profile {}); the "
                            "config asks for {} (hidden {}, profile {})",
                            path, nets::ArchitectureName(lb.architecture()), lb.hidden(),
                            sim::ProfileName(b.env().profile()),
                            nets::ArchitectureName(la.architecture()), la.hidden(),
                            sim::ProfileName(a.env().profile())));
  }
}

}  // namespace

InprocTrainer::InprocTrainer(const pb::Config& config, const std::string& run_dir, bool resume)
    : config_(config), run_dir_(run_dir), sample_rng_(config.run().seed() ^ 0x5a5a5a5a5a5a5a5aULL) {
  auto logger = log::Get("train");
  params_ = sim::ResolveEnvParams(config.env());
  const std::string ckpt = run_dir + "/" + kCheckpointFile;
  CheckpointMeta meta;
  if (resume) {
    meta = ReadCheckpointMeta(ckpt);
    CheckSameNetworks(config, meta.config, ckpt);
    normalizer_ = std::make_unique<sim::Normalizer>(meta.normstats, params_, ckpt);
  } else {
    normalizer_ = std::make_unique<sim::Normalizer>(sim::LoadNormalizer(config.env(), params_));
  }
  torch::manual_seed(config.run().seed());
  featurizer_ = std::make_unique<nets::Featurizer>(config.learner().architecture(), params_,
                                                   *normalizer_);
  sac_ = std::make_unique<Sac>(config.learner(), featurizer_->Spec(config.learner().hidden()));
  policy_ = std::make_unique<actor::TorchPolicy>(sac_->actor(), featurizer_.get(), false);
  buffer_ = std::make_unique<replay::SceneBuffer>(config.replay().capacity_transitions(),
                                                  params_.num_aircraft, params_.min_aircraft());
  for (int e = 0; e < config.actor().num_envs(); ++e) {
    envs_.emplace_back(params_, sim::EnvSeed(config.run().seed(), 0, static_cast<uint64_t>(e)));
  }

  std::filesystem::create_directories(run_dir);
  if (resume) {
    LoadCheckpointModel(ckpt, sac_.get());
    counters_ = meta.counters;
    if (meta.env_rng.size() != envs_.size()) {
      throw Error(ErrorCode::kInvalidArgument,
                  fmt::format("checkpoint '{}' has {} envs; actor.num_envs = {}", ckpt,
                              meta.env_rng.size(), envs_.size()));
    }
    for (size_t e = 0; e < envs_.size(); ++e) envs_[e].set_rng_state(meta.env_rng[e]);
    sample_rng_.SetState(meta.sample_rng);
    SetTorchRngState(meta.torch_rng);
    history_ = TruncateEpisodeLog(run_dir + "/episodes.csv", counters_.episodes,
                                  params_.episode_steps);
    csv_.open(run_dir + "/episodes.csv", std::ios::app);
    RestoreTable();
    logger->info("resuming {} at episode {} ({} updates){}", run_dir, counters_.episodes,
                 counters_.updates,
                 buffer_->transitions() > 0
                     ? fmt::format(", {} transitions in the replay table", buffer_->transitions())
                     : std::string("; the replay table refills first"));
  } else {
    csv_.open(run_dir + "/episodes.csv", std::ios::trunc);
    csv_ << "episode,env_steps,updates,reward,intrusions,drift_deg,alpha,critic_loss,"
            "actor_loss,entropy,q_mean,wall_s\n";
  }
  if (!csv_) throw Error(ErrorCode::kIo, "cannot write '" + run_dir + "/episodes.csv'");
  SaveConfig(config, run_dir + "/config.txtpb");
  last_checkpoint_updates_ = counters_.updates;
}

void InprocTrainer::Run(const std::atomic<bool>* stop) {
  auto logger = log::Get("train");
  episodes_at_start_ = counters_.episodes;
  updates_at_start_ = counters_.updates;
  started_s_ = last_report_s_ = NowS();
  logger->info("training {} on profile {}: {} episodes of {} aircraft, {} envs, batch {} {}, "
               "one update per {} env steps",
               nets::ArchitectureName(config_.learner().architecture()),
               sim::ProfileName(params_.profile), config_.run().episodes(), params_.num_aircraft,
               envs_.size(), config_.learner().batch_size(),
               config_.learner().batch_mode() == pb::JOINT_STEPS ? "joint steps" : "agent rows",
               config_.learner().update_every_env_steps());
  while (counters_.episodes < config_.run().episodes() && !(stop && stop->load())) {
    RunEpisodes();
    if (counters_.updates - last_checkpoint_updates_ >= config_.learner().checkpoint_every_updates()) {
      WriteCheckpoint();
    }
  }
  WriteCheckpoint();
  SaveTable();
  Report(true);
  if (stop && stop->load()) logger->info("stopped on request after episode {}", counters_.episodes);
}

void InprocTrainer::RunEpisodes() {
  const size_t e_count = envs_.size();
  std::vector<sim::Scene> scenes(e_count);
  std::vector<double> actions;
  std::vector<size_t> offset(e_count + 1, 0);  // each env's first action (mixed traffic)
  std::vector<float> state, act;
  const int64_t first_episode = counters_.episodes;
  for (auto& env : envs_) env.Reset();
  for (size_t e = 0; e < e_count; ++e) {
    offset[e + 1] = offset[e] + 2 * static_cast<size_t>(envs_[e].num_aircraft());
  }
  actions.resize(offset[e_count]);
  const int update_every = config_.learner().update_every_env_steps();
  while (!envs_[0].done()) {
    for (size_t e = 0; e < e_count; ++e) scenes[e] = envs_[e].scene();
    policy_->ActBatch(scenes, actions);
    for (size_t e = 0; e < e_count; ++e) {
      sim::Env& env = envs_[e];
      const int step = env.step_index();
      const int n = env.num_aircraft();
      const std::span<const double> a(actions.data() + offset[e], offset[e + 1] - offset[e]);
      env.Step(a);
      state.resize(static_cast<size_t>(n * replay::kStateFloats));
      act.resize(static_cast<size_t>(2 * n));
      for (size_t k = 0; k < act.size(); ++k) act[k] = static_cast<float>(std::clamp(a[k], -1.0, 1.0));
      replay::PackScene(scenes[e], state);
      replay::StepRecordView rec;
      rec.stream = e;
      rec.episode = static_cast<uint64_t>(first_episode + static_cast<int64_t>(e));
      rec.step_index = step;
      rec.num_aircraft = n;
      rec.state = state;
      rec.action = act;
      rec.reward = env.rewards();
      rec.policy_version = static_cast<uint64_t>(counters_.updates);
      buffer_->Insert(rec);
      if (env.done()) {
        replay::PackScene(env.scene(), state);
        rec.step_index = step + 1;
        rec.action = {};
        rec.reward = {};
        buffer_->Insert(rec);
      }
      ++counters_.env_steps;
      agent_steps_ += n;
      if (counters_.env_steps % update_every == 0 &&
          buffer_->transitions() >= config_.replay().min_size_transitions()) {
        auto batch = SampleBatch(*buffer_, *featurizer_, config_.learner().batch_mode(),
                                 config_.learner().batch_size(), &sample_rng_);
        if (batch) {
          last_update_ = sac_->Update(batch->batch);
          counters_.updates = sac_->updates();
        }
      }
    }
    if (NowS() - last_report_s_ >= 5.0) Report(false);
  }
  const double wall = NowS() - started_s_;
  for (auto& env : envs_) {
    const sim::EpisodeMetrics m = env.episode_metrics();
    history_.push_back(m);
    ++counters_.episodes;
    csv_ << fmt::format("{},{},{},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.2f}\n",
                        counters_.episodes, counters_.env_steps, counters_.updates, m.reward,
                        m.intrusions, m.drift_deg, last_update_.alpha, last_update_.critic_loss,
                        last_update_.actor_loss, last_update_.entropy, last_update_.q_mean, wall);
  }
  csv_.flush();
}

// The table is saved with the run's last checkpoint only (it may be large) and tagged with the
// env step count, so a resume from a later periodic checkpoint does not take a stale table.
void InprocTrainer::SaveTable() {
  Sections extra;
  extra["trainer.env_steps"] = std::to_string(counters_.env_steps);
  replay::WriteTableFile(run_dir_ + "/" + replay::kTableFile, *buffer_, std::move(extra));
}

void InprocTrainer::RestoreTable() {
  const std::string path = run_dir_ + "/" + replay::kTableFile;
  if (!std::filesystem::exists(path)) return;
  replay::SceneBuffer restored(config_.replay().capacity_transitions(), params_.num_aircraft,
                               params_.min_aircraft());
  const Sections extra = replay::ReadTableFile(path, &restored);
  const auto it = extra.find("trainer.env_steps");
  if (it == extra.end() || it->second != std::to_string(counters_.env_steps)) {
    log::Get("train")->warn("replay table '{}' is not from the checkpoint's step ({}); not used",
                            path, counters_.env_steps);
    return;
  }
  *buffer_ = std::move(restored);
}

void InprocTrainer::WriteCheckpoint() {
  CheckpointMeta meta;
  meta.config = config_;
  meta.normstats = normalizer_->stats();
  meta.counters = counters_;
  for (const auto& env : envs_) meta.env_rng.push_back(env.rng_state());
  meta.sample_rng = sample_rng_.GetState();
  meta.torch_rng = TorchRngState();
  SaveCheckpoint(run_dir_ + "/" + kCheckpointFile, meta, *sac_);
  last_checkpoint_updates_ = counters_.updates;
  log::Get("train")->debug("checkpoint at episode {}, {} updates", counters_.episodes,
                           counters_.updates);
  if (!history_.empty()) {
    sim::RenderLearningCurves(
        history_,
        fmt::format("{} ({}), profile {}, {} episodes", config_.run().run_id(),
                    nets::ArchitectureName(config_.learner().architecture()),
                    sim::ProfileName(params_.profile), counters_.episodes),
        100, run_dir_ + "/learning_curves.png");
  }
}

void InprocTrainer::Report(bool final) {
  const double now = NowS();
  last_report_s_ = now;
  const double elapsed = std::max(1e-9, now - started_s_);
  const int64_t done = counters_.episodes - episodes_at_start_;
  const int64_t todo = config_.run().episodes() - counters_.episodes;
  const size_t window = std::min<size_t>(100, history_.size());
  double r = 0, in = 0, d = 0;
  for (size_t k = history_.size() - window; k < history_.size(); ++k) {
    r += history_[k].reward;
    in += history_[k].intrusions;
    d += history_[k].drift_deg;
  }
  const double w = std::max<size_t>(1, window);
  const double agent_steps = static_cast<double>(agent_steps_);
  log::Get("train")->info(
      "{}episode {}/{} | last {}: reward {:.2f}, intrusions {:.2f}, drift {:.1f} deg | alpha "
      "{:.3g} | {:.1f} updates/s | {:.0f} agent-steps/s | {}",
      final ? "done: " : "", counters_.episodes, config_.run().episodes(), window, r / w, in / w,
      d / w, last_update_.alpha, (counters_.updates - updates_at_start_) / elapsed,
      agent_steps / elapsed,
      final ? "elapsed " + FormatDuration(elapsed)
            : "ETA " + FormatDuration(done > 0 ? elapsed / done * todo : -1));
}

}  // namespace skysep::learner
