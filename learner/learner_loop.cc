#include "learner/learner_loop.h"

#include <cstring>
#include <filesystem>

#include <fmt/format.h>

#include "common/seeds.h"
#include "common/checkpoint_file.h"
#include "common/config.h"
#include "common/error.h"
#include "common/heap.h"
#include "common/log.h"
#include "common/nets/weights.h"
#include "common/sim/render.h"
#include "learner/batch.h"
#include "learner/checkpoint.h"
#include "learner/episode_log.h"
#include "learner/learner_config.h"

namespace skysep::learner {

namespace {

const char* AttentionName(pb::LearnerConfig::Attention a) {
  return a == pb::LearnerConfig::ADDITIVE ? "additive" : "dot";
}

// The networks a config asks for must match a checkpoint's exactly.
void CheckSameNetworks(const pb::Config& a, const pb::Config& b, const std::string& path) {
  const auto& la = a.learner();
  const auto& lb = b.learner();
  if (la.algorithm() != lb.algorithm()) {
    throw Error(
        ErrorCode::kInvalidArgument,
        fmt::format("checkpoint '{}' was trained with learner.algorithm = {}; the config "
                    "asks for {} (their networks differ)",
                    path, pb::Algorithm_Name(lb.algorithm()), pb::Algorithm_Name(la.algorithm())));
  }
  if (la.networks() != lb.networks()) {
    throw Error(
        ErrorCode::kInvalidArgument,
        fmt::format("checkpoint '{}' was trained with learner.networks = {}; the config "
                    "asks for {} (their networks compute differently)",
                    path, nets::NetworksName(lb.networks()), nets::NetworksName(la.networks())));
  }
  if (la.attention() != lb.attention()) {
    throw Error(ErrorCode::kInvalidArgument,
                fmt::format("checkpoint '{}' was trained with learner.attention = {}; the config "
                            "asks for {} (their networks differ)",
                            path, AttentionName(lb.attention()), AttentionName(la.attention())));
  }
  if (la.architecture() != lb.architecture() || la.hidden() != lb.hidden() ||
      a.env().profile() != b.env().profile()) {
    throw Error(
        ErrorCode::kInvalidArgument,
        fmt::format("checkpoint '{}' was trained with {} (hidden {}, profile {}); the "
                    "config asks for {} (hidden {}, profile {})",
                    path, nets::ArchitectureName(lb.architecture()), lb.hidden(),
                    sim::ProfileName(b.env().profile()), nets::ArchitectureName(la.architecture()),
                    la.hidden(), sim::ProfileName(a.env().profile())));
  }
}

// Rank 0's `bytes` on every rank: the size, then the bytes, each a broadcast.
std::string ShareBytes(Collective* c, const std::string& bytes) {
  auto size = torch::tensor({static_cast<int64_t>(bytes.size())}, torch::kInt64);
  c->Broadcast(size);
  auto buf = torch::empty({size.item<int64_t>()}, torch::kUInt8);
  if (c->rank() == 0) std::memcpy(buf.data_ptr(), bytes.data(), bytes.size());
  c->Broadcast(buf);
  return std::string(reinterpret_cast<const char*>(buf.data_ptr<uint8_t>()),
                     static_cast<size_t>(buf.numel()));
}

}  // namespace

LearnerLoop::LearnerLoop(const pb::Config& config, const std::string& run_dir, bool resume,
                         BatchSource* source, Publisher<pb::Weights>* weights,
                         LearnerOptions options)
    : config_(config),
      run_dir_(run_dir),
      source_(source),
      weights_(weights),
      options_(std::move(options)),
      collective_(options_.collective) {
  params_ = sim::ResolveEnvParams(config.env());
  const bool lead = rank() == 0;
  if (lead) lock_ = std::make_unique<RunLock>(run_dir);
  const std::string ckpt = run_dir + "/" + kCheckpointFile;
  CheckpointMeta meta;
  if (!lead) {
    // Everything else comes from rank 0, which alone reads the run directory.
    pb::NormStats stats;
    if (!stats.ParseFromString(ShareBytes(collective_, ""))) {
      throw Error(ErrorCode::kCorrupt, "the normalisation sent by learner rank 0 does not parse");
    }
    normalizer_ = std::make_unique<sim::Normalizer>(stats, params_, "learner rank 0");
  } else if (resume) {
    meta = ReadCheckpointMeta(ckpt);
    CheckSameNetworks(config, meta.config, ckpt);
    normalizer_ = std::make_unique<sim::Normalizer>(meta.normstats, params_, ckpt);
  } else {
    normalizer_ = std::make_unique<sim::Normalizer>(sim::LoadNormalizer(config.env(), params_));
  }
  featurizer_ =
      std::make_unique<nets::Featurizer>(config.learner().architecture(), params_, *normalizer_);
  featurizer_->set_nearest_keys(config.learner().attention_k());
  torch::manual_seed(seeds::LearnerTorch(config.run().seed()));
  sac_ = std::make_unique<Sac>(config.learner(), featurizer_->Spec(config.learner()));
  sac_->set_collective(collective_);
  if (!lead) {
    sac_->LoadFromString(ShareBytes(collective_, ""));
    last_checkpoint_ = sac_->updates();
    // Its own policy noise: the ranks' shards are different rows, their draws must differ too.
    torch::manual_seed(seeds::LearnerRankNoise(config.run().seed(), rank()));
    return;
  }
  const pb::LearnerConfig& l = config.learner();
  if (l.attention() != pb::LearnerConfig::DOT || l.attention_k() > 0 ||
      l.attention_lr_final_scale() != 1) {
    log::Get("learner")->info(
        "encoder: {}, {} keys{}",
        l.architecture() == pb::REL_GRU                ? "GRU"
        : l.attention() == pb::LearnerConfig::ADDITIVE ? "additive attention"
                                                       : "dot-product attention",
        l.attention_k() > 0 ? fmt::format("the {} nearest", l.attention_k()) : std::string("all"),
        l.attention_lr_final_scale() != 1
            ? fmt::format(", learning rates x1 to x{:g} from episode {} to {}",
                          l.attention_lr_final_scale(), l.attention_lr_decay_start_episode(),
                          l.attention_lr_decay_end_episode())
            : std::string());
  }
  PrepareRunDir(run_dir);
  const std::string csv = run_dir + "/episodes.csv";
  if (resume) {
    LoadCheckpointModel(ckpt, sac_.get());
    episodes_ = meta.counters.episodes;
    history_ = TruncateEpisodeLog(csv, episodes_, params_.episode_steps, kEpisodeLogHeader);
    AppendRunEvent(run_dir, {episodes_, "resume",
                             fmt::format("from the checkpoint at {} updates", sac_->updates())});
  }
  if (resume && std::filesystem::exists(csv) && std::filesystem::file_size(csv) > 0) {
    CreateRegularFile(csv, false);
    csv_.open(csv, std::ios::app);
  } else {
    CreateRegularFile(csv, true);
    csv_.open(csv, std::ios::trunc);
    csv_ << kEpisodeLogHeader << "\n";
  }
  if (!csv_) throw Error(ErrorCode::kIo, "cannot write '" + csv + "'");
  SaveConfig(config, run_dir + "/config.txtpb");
  last_checkpoint_ = sac_->updates();
  if (const int64_t keep = config.run().keep_actor_every_episodes(); keep > 0) {
    kept_actor_bucket_ = episodes_ / keep;
  }
  if (config.run().tensorboard()) {
    tensorboard_ = std::make_unique<RunTensorboard>(run_dir, resume, episodes_, sac_->updates());
    if (config.actor().shield_horizon_s() > 0) tensorboard_->set_shielded(config.env().dt_s());
    for (const sim::EpisodeMetrics& m : history_)
      tensorboard_->Prime(m.reward, m.intrusions, m.drift_deg);
    tb_updates_ = sac_->updates();
  }
  if (collective_ != nullptr) {
    ShareBytes(collective_, normalizer_->stats().SerializeAsString());
    ShareBytes(collective_, sac_->SaveToString());
    log::Get("learner")->info("learner rank 0: sent {} other rank(s) the networks at update {}",
                              collective_->size() - 1, sac_->updates());
  }
}

void LearnerLoop::PublishWeights() {
  if (rank() != 0) return;
  pb::Weights w;
  w.set_version(static_cast<uint64_t>(sac_->updates()));
  w.set_blob(nets::ExportActorWeights(sac_->actor()));
  weights_->Publish(w);
}

bool LearnerLoop::Vote(StopVote vote) {
  // The last slot carries rank 0's episode count: every rank schedules by the same one.
  auto t = torch::zeros({collective_->size() + 1}, torch::kInt64);
  t[collective_->rank()] = static_cast<int64_t>(vote);
  if (collective_->rank() == 0) t[collective_->size()] = episodes_;
  collective_->AllReduceSum(t);
  group_episodes_ = t[collective_->size()].item<int64_t>();
  votes_.clear();
  bool stop = false;
  for (int r = 0; r < collective_->size(); ++r) {
    votes_.push_back(static_cast<StopVote>(t[r].item<int64_t>()));
    stop = stop || votes_.back() != StopVote::kNone;
  }
  return stop;
}

void LearnerLoop::CompareChecksums() {
  const auto names = sac_->NetworkNames();
  const auto mine = sac_->Checksums();
  const int64_t n = static_cast<int64_t>(mine.size());
  auto t = torch::zeros({collective_->size(), n}, torch::kInt64);
  for (int64_t k = 0; k < n; ++k) t[collective_->rank()][k] = mine[static_cast<size_t>(k)];
  collective_->AllReduceSum(t);
  for (int64_t k = 0; k < n; ++k) {
    for (int r = 1; r < collective_->size(); ++r) {
      if (t[r][k].item<int64_t>() != t[0][k].item<int64_t>()) {
        throw Error(
            ErrorCode::kInternal,
            fmt::format("learner ranks disagree after update {}: rank {}'s {} differs from "
                        "rank 0's (the ranks must run the same skysep build and config){}",
                        sac_->updates(), r, names[static_cast<size_t>(k)],
                        rank() == 0 ? fmt::format("; the last checkpoint in {} holds update {}",
                                                  run_dir_, last_checkpoint_)
                                    : ""));
      }
    }
  }
}

LearnerLoop::StepResult LearnerLoop::Step(std::chrono::milliseconds timeout, StopVote vote) {
  std::optional<pb::SampledBatch> wire;
  if (vote == StopVote::kNone) {
    const auto t0 = std::chrono::steady_clock::now();
    wire = source_->Next(timeout);
    const double waited =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    wait_s_ += waited;
    tb_wait_s_ += waited;
    if (!wire) return StepResult::kWaiting;
  }
  if (collective_ != nullptr) {
    if (Vote(vote)) return StepResult::kStop;
  } else if (vote != StopVote::kNone) {
    votes_ = {vote};
    return StepResult::kStop;
  }
  const TrainingBatch b = BatchFromWire(*wire, *featurizer_);
  const int64_t schedule_episodes = collective_ != nullptr ? group_episodes_ : episodes_;
  const double scale = EncoderLrScale(config_.learner(), schedule_episodes);
  if (scale != sac_->encoder_lr_scale() && rank() == 0 &&
      (sac_->encoder_lr_scale() == 1 || scale == config_.learner().attention_lr_final_scale())) {
    log::Get("learner")->info(
        "episode {}: the encoder's learning rates {} (x{:g})", schedule_episodes,
        scale == 0                                              ? "are frozen"
        : scale == config_.learner().attention_lr_final_scale() ? "reach their final scale"
                                                                : "start to decay",
        scale);
  }
  sac_->set_encoder_lr_scale(scale);
  try {
    last_ = sac_->Update(b.batch);
  } catch (const Error& e) {
    if (e.code() != ErrorCode::kDiverged) throw;
    throw Error(ErrorCode::kDiverged,
                fmt::format("{}; training stopped: no weights or checkpoint written after it (the "
                            "last checkpoint in {} holds update {}); lower the learning rates or "
                            "check the config's rewards and normalisation",
                            e.what(), run_dir_, last_checkpoint_));
  }
  lag_sum_ += static_cast<double>(sac_->updates()) - b.mean_policy_version;
  ++lag_count_;
  tb_lag_sum_ += static_cast<double>(sac_->updates()) - b.mean_policy_version;
  ++tb_lag_count_;
  if (tensorboard_ && sac_->updates() % config_.run().tensorboard_every_updates() == 0) {
    WriteUpdateScalars();
  }
  if (collective_ != nullptr && sac_->updates() % config_.learner().checksum_every_updates() == 0) {
    CompareChecksums();
  }
  if (sac_->updates() % config_.learner().publish_every_updates() == 0) PublishWeights();
  if (options_.periodic_checkpoints &&
      sac_->updates() - last_checkpoint_ >= config_.learner().checkpoint_every_updates()) {
    Checkpoint();
  }
  return StepResult::kUpdated;
}

void LearnerLoop::OnEpisode(const pb::EpisodeReport& r) {
  if (done()) return;  // reports of episodes that ended after the run's last one
  ++episodes_;
  history_.push_back({r.reward(), r.intrusions(), r.drift_deg(), params_.episode_steps, {}});
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  csv_ << fmt::format("{},{},{},{},{},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.2f}\n", episodes_,
                      r.actor_id(), r.env_id(), r.policy_version(), sac_->updates(), r.reward(),
                      r.intrusions(), r.drift_deg(), last_.alpha, last_.critic_loss, wall);
  csv_.flush();
  if (tensorboard_) tensorboard_->OnEpisode(episodes_, r);
}

void LearnerLoop::WriteUpdateScalars() {
  const auto now = std::chrono::steady_clock::now();
  const double dt = std::max(1e-9, std::chrono::duration<double>(now - tb_time_).count());
  tensorboard_->OnUpdates(sac_->updates(), last_,
                          static_cast<double>(sac_->updates() - tb_updates_) / dt,
                          sac_->precision().bf16,
                          tb_lag_count_ > 0 ? tb_lag_sum_ / static_cast<double>(tb_lag_count_) : 0,
                          std::min(1.0, tb_wait_s_ / dt));
  tb_time_ = now;
  tb_updates_ = sac_->updates();
  tb_lag_sum_ = tb_wait_s_ = 0;
  tb_lag_count_ = 0;
}

void LearnerLoop::Checkpoint() {
  if (rank() != 0) {
    // Only rank 0 writes; every rank hands back its freed pages at the same cadence.
    last_checkpoint_ = sac_->updates();
    heap::ReturnFreedPages();
    return;
  }
  CheckpointMeta meta;
  meta.config = config_;
  meta.normstats = normalizer_->stats();
  meta.counters.episodes = episodes_;
  meta.counters.updates = sac_->updates();
  if (options_.checkpoint_extras) options_.checkpoint_extras(&meta);
  SaveCheckpoint(run_dir_ + "/" + kCheckpointFile, meta, *sac_);
  last_checkpoint_ = sac_->updates();
  if (const int64_t keep = config_.run().keep_actor_every_episodes();
      keep > 0 && episodes_ / keep > kept_actor_bucket_) {
    // The first checkpoint past each multiple of `keep`: named by the episodes it has seen.
    const std::string dir = run_dir_ + "/actors";
    PrepareRunDir(dir);
    const std::string kept = fmt::format("{}/actor-ep{:06d}.skyckpt", dir, episodes_);
    WriteFileAtomic(kept, ReadFile(run_dir_ + "/" + kActorFile));
    kept_actor_bucket_ = episodes_ / keep;
    log::Get("learner")->info("episode {}: actor weights kept as {}", episodes_, kept);
  }
  if (!history_.empty()) {
    std::vector<sim::CurveMark> marks;
    for (const RunEvent& e : ReadRunEvents(run_dir_)) marks.push_back({e.episode, e.event});
    sim::RenderLearningCurves(
        history_,
        fmt::format("{} ({}), {} episodes", config_.run().run_id(),
                    nets::ArchitectureName(config_.learner().architecture()), episodes_),
        100, run_dir_ + "/learning_curves.png", marks);
  }
  heap::ReturnFreedPages();  // the checkpoint's and the figure's transients (common/heap.h)
}

pb::LearnerStatus LearnerLoop::Status() {
  const auto now = std::chrono::steady_clock::now();
  const double dt = std::max(1e-9, std::chrono::duration<double>(now - status_time_).count());
  pb::LearnerStatus s;
  s.set_updates(sac_->updates());
  s.set_updates_per_s(static_cast<double>(sac_->updates() - status_updates_) / dt);
  s.set_critic_loss(last_.critic_loss);
  s.set_actor_loss(last_.actor_loss);
  s.set_alpha(last_.alpha);
  s.set_entropy(last_.entropy);
  s.set_policy_lag(lag_count_ > 0 ? lag_sum_ / static_cast<double>(lag_count_) : 0);
  s.set_wait_fraction(std::min(1.0, wait_s_ / dt));
  s.set_episodes(episodes_);
  s.set_precision(sac_->precision().name());
  s.set_episodes_target(config_.run().episodes());
  if (collective_ != nullptr) {
    const Collective::Stats c = collective_->stats();
    const int64_t du = sac_->updates() - status_updates_;
    s.set_rank(collective_->rank());
    s.set_num_learners(collective_->size());
    s.set_collective_fraction(std::min(1.0, (c.seconds - status_collective_.seconds) / dt));
    s.set_collective_bytes_per_update(
        du > 0 ? static_cast<double>(c.bytes - status_collective_.bytes) / static_cast<double>(du)
               : 0);
    status_collective_ = c;
  } else {
    s.set_num_learners(1);
  }
  status_time_ = now;
  status_updates_ = sac_->updates();
  wait_s_ = 0;
  lag_sum_ = 0;
  lag_count_ = 0;
  return s;
}

}  // namespace skysep::learner
