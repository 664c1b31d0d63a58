#include "monitor/run_state.h"

#include <algorithm>
#include <cctype>
#include <cmath>

#include <fmt/format.h>

#include "common/config.h"
#include "common/json.h"
#include "common/log.h"

namespace skysep::monitor {

namespace {

// A finite number as JSON (null otherwise: JSON has no inf or nan).
std::string Num(double v) { return std::isfinite(v) ? fmt::format("{:.6g}", v) : "null"; }

// A Prometheus sample value.
std::string PromNum(double v) {
  if (std::isnan(v)) return "NaN";
  if (std::isinf(v)) return v > 0 ? "+Inf" : "-Inf";
  return fmt::format("{:.9g}", v);
}

// A label value: backslash, quote and newline escaped.
std::string PromLabel(const std::string& v) {
  std::string out;
  for (char c : v) {
    if (c == '\\' || c == '"') out += '\\';
    if (c == '\n') {
      out += "\\n";
      continue;
    }
    out += c;
  }
  return out;
}

struct Means {
  double reward = 0, intrusions = 0, drift_deg = 0, los = 0, min_sep = 0;
  size_t n = 0, safety_n = 0;
};

Means LastMeans(const std::deque<EpisodePoint>& eps, size_t window) {
  Means m;
  const size_t from = eps.size() > window ? eps.size() - window : 0;
  for (size_t i = from; i < eps.size(); ++i) {
    const EpisodePoint& e = eps[i];
    m.reward += e.reward;
    m.intrusions += e.intrusions;
    m.drift_deg += e.drift_deg;
    ++m.n;
    if (e.has_safety) {
      m.los += e.los_per_aircraft_hour;
      m.min_sep += e.min_separation_frac;
      ++m.safety_n;
    }
  }
  if (m.n > 0) {
    m.reward /= static_cast<double>(m.n);
    m.intrusions /= static_cast<double>(m.n);
    m.drift_deg /= static_cast<double>(m.n);
  }
  if (m.safety_n > 0) {
    m.los /= static_cast<double>(m.safety_n);
    m.min_sep /= static_cast<double>(m.safety_n);
  }
  return m;
}

}  // namespace

std::string TrajectoryJson(const pb::EpisodeTrajectory& t) {
  const auto floats = [](const google::protobuf::RepeatedField<float>& v) {
    std::string out = "[";
    for (int i = 0; i < v.size(); ++i) {
      if (i > 0) out += ',';
      out += std::isfinite(v[i]) ? fmt::format("{:.1f}", v[i]) : std::string("0");
    }
    return out + "]";
  };
  std::string conflict;
  conflict.reserve(t.conflict().size());
  for (char c : t.conflict()) conflict.push_back(c ? '1' : '0');
  return fmt::format(
      "{{\"actor_id\":{},\"episode\":{},\"policy_version\":{},\"num_aircraft\":{},\"frames\":{},"
      "\"dt_s\":{},\"separation_m\":{},\"reward\":{},\"intrusions\":{},\"drift_deg\":{},"
      "\"airspace\":{},\"targets\":{},\"xy\":{},\"conflict\":\"{}\"}}",
      t.actor_id(), t.episode(), t.policy_version(), t.num_aircraft(), t.frames(), Num(t.dt_s()),
      Num(t.separation_m()), Num(t.reward()), Num(t.intrusions()), Num(t.drift_deg()),
      floats(t.airspace_xy()), floats(t.target_xy()), floats(t.xy()), conflict);
}

RunLine SummaryOf(const RunState& r) {
  RunLine l;
  const Means m = LastMeans(r.episodes, 100);
  l.reward = m.reward;
  l.intrusions = m.intrusions;
  l.drift_deg = m.drift_deg;
  l.last_n = m.n;
  if (r.replay) l.replay = *r.replay;
  if (const auto it = r.learners.find(0); it != r.learners.end()) l.learner = it->second;
  return l;
}

std::string TerminalLine(const std::string& run, const RunState& r, const Verdict& v,
                         double now_s) {
  const RunLine l = SummaryOf(r);
  int silent = 0;
  for (const auto& [name, a] : r.actors) silent += a.seen.silent(now_s) ? 1 : 0;
  std::string out = fmt::format(
      "{} | {} actors{}, {} episodes, last {}: reward {:.2f} intrusions {:.2f} drift {:.1f} | "
      "replay {} transitions, {:.0f} in/s, {:.0f} out/s | learner {} updates, {:.1f}/s, alpha "
      "{:.3g}, lag {:.0f}, waiting {:.0f}% | {}",
      run, r.actors.size(), silent > 0 ? fmt::format(" ({} silent)", silent) : "", r.episodes_total,
      l.last_n, l.reward, l.intrusions, l.drift_deg, l.replay.transitions(),
      l.replay.inserts_per_s(), l.replay.samples_per_s(), l.learner.updates(),
      l.learner.updates_per_s(), l.learner.alpha(), l.learner.policy_lag(),
      100 * l.learner.wait_fraction(), v.kind);
  for (const auto& [rank, st] : r.learners) {
    if (rank == 0) {
      // The rest of rank 0's figures are on the run's line.
      if (st.num_learners() > 1) {
        out += fmt::format("\n           learner rank 0: in collectives {:.0f}% ({:.2f} MB/update)",
                           100 * st.collective_fraction(), st.collective_bytes_per_update() / 1e6);
      }
      continue;
    }
    out += fmt::format(
        "\n           learner rank {}: {} updates, {:.1f}/s, in collectives {:.0f}% ({:.2f} "
        "MB/update), waiting for batches {:.0f}%{}",
        rank, st.updates(), st.updates_per_s(), 100 * st.collective_fraction(),
        st.collective_bytes_per_update() / 1e6, 100 * st.wait_fraction(),
        r.learners_seen.at(rank).silent(now_s) ? " (silent)" : "");
  }
  return out;
}

RunState* MonitorState::Admit(const std::string& run, const std::string& sender) {
  if (ValidRunId(run) && (sender.empty() || ValidRunId(sender))) return &runs_[run];
  if (refused_names_++ == 0) {
    std::string shown;
    for (const char c : run.substr(0, 64)) shown += (c >= 0x20 && c < 0x7f) ? c : '?';
    log::Get("monitor")->warn(
        "dropped a message whose run id or sender ('{}') is not a valid name ({}); further ones "
        "are counted, not logged",
        shown, kRunIdRule);
  }
  return nullptr;
}

void MonitorState::OnEpisode(const std::string& run, const std::string& sender,
                             const pb::EpisodeReport& m, Clock::time_point at) {
  RunState* admitted = Admit(run, sender);
  if (!admitted) return;
  RunState& r = *admitted;
  const double t = SecondsAt(at);
  ActorView& a = r.actors[sender];
  a.seen.last_s = t;
  // Episodes that end after the run's last are not the run's (the learner does not log them).
  const auto lead = r.learners.find(0);
  if (lead != r.learners.end() && lead->second.episodes_target() > 0 &&
      r.episodes_total >= lead->second.episodes_target()) {
    ++r.episodes_after_end;
    return;
  }
  EpisodePoint p;
  p.n = ++r.episodes_total;
  p.actor = sender;
  p.reward = m.reward();
  p.intrusions = m.intrusions();
  p.drift_deg = m.drift_deg();
  p.has_safety = m.aircraft_hours() > 0;
  if (p.has_safety) {
    p.los_per_aircraft_hour = static_cast<double>(m.los_events()) / m.aircraft_hours();
    p.min_separation_frac = m.min_separation_frac();
  }
  p.t_s = t;
  r.episodes.push_back(std::move(p));
  if (r.episodes.size() > kMaxEpisodesKept) r.episodes.pop_front();
  ++a.episodes;
  if (a.first_episode_s < 0) a.first_episode_s = t;
}

void MonitorState::OnActorStatus(const std::string& run, const std::string& sender,
                                 const pb::ActorStatus& m, Clock::time_point at) {
  RunState* r = Admit(run, sender);
  if (!r) return;
  ActorView& a = r->actors[sender];
  a.status = m;
  a.seen.last_s = SecondsAt(at);
}

void MonitorState::OnReplayStatus(const std::string& run, const pb::ReplayStatus& m,
                                  Clock::time_point at) {
  RunState* admitted = Admit(run);
  if (!admitted) return;
  RunState& r = *admitted;
  r.replay = m;
  r.replay_seen.last_s = SecondsAt(at);
}

void MonitorState::OnLearnerStatus(const std::string& run, const pb::LearnerStatus& m,
                                   Clock::time_point at) {
  RunState* admitted = Admit(run);
  if (!admitted) return;
  RunState& r = *admitted;
  // A rank beyond the group's size is not a rank of this run's group.
  if (m.rank() < 0 || (m.num_learners() > 0 && m.rank() >= m.num_learners())) return;
  r.learners[m.rank()] = m;
  r.learners_seen[m.rank()].last_s = SecondsAt(at);
}

void MonitorState::OnTrajectory(const std::string& run, const pb::EpisodeTrajectory& m,
                                Clock::time_point at) {
  RunState* admitted = Admit(run);
  if (!admitted) return;
  RunState& r = *admitted;
  r.airspace = m;
  (void)at;
}

void MonitorState::OnStop(const std::string& run) {
  if (RunState* r = Admit(run)) r->stopped = true;
}

const RunState* MonitorState::run(const std::string& id) const {
  const auto it = runs_.find(id);
  return it == runs_.end() ? nullptr : &it->second;
}

Verdict MonitorState::VerdictOf(const std::string& run, double now_s) const {
  const RunState* r = this->run(run);
  if (r == nullptr) return {"unknown", "no such run"};
  BottleneckInputs in;
  const auto lead = r->learners.find(0);
  in.has_learner = lead != r->learners.end() && !r->learners_seen.at(0).silent(now_s);
  if (in.has_learner) {
    // Every rank waits for its own batches: the group waits as much as its slowest-fed rank.
    for (const auto& [rank, st] : r->learners) {
      if (!r->learners_seen.at(rank).silent(now_s)) {
        in.learner_wait_fraction = std::max(in.learner_wait_fraction, st.wait_fraction());
      }
    }
  }
  in.has_replay = r->replay.has_value() && !r->replay_seen.silent(now_s);
  if (in.has_replay) {
    in.replay_transitions = r->replay->transitions();
    in.replay_min_transitions = r->replay->min_size_transitions();
  }
  double held = 0;
  for (const auto& [name, a] : r->actors) {
    if (!a.status || a.seen.silent(now_s)) continue;
    held += a.status->held_fraction();
    ++in.actors;
  }
  in.actors_held_fraction = in.actors > 0 ? held / in.actors : 0;
  if (r->stopped) return {"stopped", "the run's learner published stop"};
  return JudgeBottleneck(in);
}

std::string MonitorState::RunsJson() const {
  std::string out = "{\"runs\":[";
  bool first = true;
  for (const auto& [id, r] : runs_) {
    if (!first) out += ',';
    out += JsonString(id);
    first = false;
  }
  return out + "]}";
}

std::string MonitorState::RunJson(const std::string& run, double now_s, int64_t since) const {
  const RunState* r = this->run(run);
  if (r == nullptr) return "";
  const Verdict v = VerdictOf(run, now_s);
  const Means m = LastMeans(r->episodes, 100);
  std::string out = fmt::format(
      "{{\"run\":{},\"now_s\":{},\"stopped\":{},\"episodes_total\":{},\"verdict\":{{\"kind\":{},"
      "\"why\":{}}},\"last100\":{{\"n\":{},\"reward\":{},\"intrusions\":{},\"drift_deg\":{},"
      "\"los_per_aircraft_hour\":{},\"min_separation_frac\":{}}},",
      JsonString(run), Num(now_s), r->stopped ? "true" : "false", r->episodes_total,
      JsonString(v.kind), JsonString(v.why), m.n, Num(m.reward), Num(m.intrusions),
      Num(m.drift_deg), m.safety_n > 0 ? Num(m.los) : "null",
      m.safety_n > 0 ? Num(m.min_sep) : "null");
  // The replay.
  if (r->replay) {
    const pb::ReplayStatus& s = *r->replay;
    out += fmt::format(
        "\"replay\":{{\"silent\":{},\"last_seen_s\":{},\"transitions\":{},\"capacity\":{},"
        "\"min_size\":{},\"inserts_per_s\":{},\"samples_per_s\":{},\"samples_per_insert\":{},"
        "\"samples_per_insert_target\":{},\"dropped_records\":{}}},",
        r->replay_seen.silent(now_s) ? "true" : "false", Num(r->replay_seen.last_s),
        s.transitions(), s.capacity_transitions(), s.min_size_transitions(), Num(s.inserts_per_s()),
        Num(s.samples_per_s()),
        s.inserts_per_s() > 0 ? Num(s.samples_per_s() / s.inserts_per_s()) : "null",
        s.samples_per_insert_target() > 0 ? Num(s.samples_per_insert_target()) : "null",
        s.dropped_records());
  } else {
    out += "\"replay\":null,";
  }
  out += "\"learners\":[";
  bool first = true;
  for (const auto& [rank, s] : r->learners) {
    const Seen& seen = r->learners_seen.at(rank);
    out += fmt::format(
        "{}{{\"rank\":{},\"num_learners\":{},\"silent\":{},\"last_seen_s\":{},\"updates\":{},"
        "\"updates_per_s\":{},\"critic_loss\":{},\"alpha\":{},\"entropy\":{},\"policy_lag\":{},"
        "\"wait_fraction\":{},\"collective_fraction\":{},\"precision\":{}}}",
        first ? "" : ",", rank, s.num_learners(), seen.silent(now_s) ? "true" : "false",
        Num(seen.last_s), s.updates(), Num(s.updates_per_s()), Num(s.critic_loss()), Num(s.alpha()),
        Num(s.entropy()), Num(s.policy_lag()), Num(s.wait_fraction()), Num(s.collective_fraction()),
        JsonString(s.precision().empty() ? "?" : s.precision()));
    first = false;
  }
  out += "],\"actors\":[";
  first = true;
  for (const auto& [name, a] : r->actors) {
    const bool st = a.status.has_value();
    out += fmt::format(
        "{}{{\"name\":{},\"silent\":{},\"last_seen_s\":{},\"episodes\":{},\"env_steps_per_s\":{},"
        "\"transitions_per_s\":{},\"held_fraction\":{},\"policy_version\":{}}}",
        first ? "" : ",", JsonString(name), a.seen.silent(now_s) ? "true" : "false",
        Num(a.seen.last_s), a.episodes, st ? Num(a.status->env_steps_per_s()) : "null",
        st ? Num(a.status->transitions_per_s()) : "null",
        st ? Num(a.status->held_fraction()) : "null",
        st ? std::to_string(a.status->policy_version()) : "null");
    first = false;
  }
  out += fmt::format("],\"airspace_episode\":{},\"episodes\":[",
                     r->airspace ? std::to_string(r->airspace->episode()) : "null");
  first = true;
  for (const EpisodePoint& e : r->episodes) {
    if (e.n <= since) continue;
    out += fmt::format("{}[{},{},{},{},{},{},{}]", first ? "" : ",", e.n, Num(e.reward),
                       Num(e.intrusions), Num(e.drift_deg),
                       e.has_safety ? Num(e.los_per_aircraft_hour) : "null",
                       e.has_safety ? Num(e.min_separation_frac) : "null", Num(e.t_s));
    first = false;
  }
  return out + "]}";
}

std::string MonitorState::AirspaceJson(const std::string& run) const {
  const RunState* r = this->run(run);
  if (r == nullptr || !r->airspace) return "";
  return TrajectoryJson(*r->airspace);
}

std::string MonitorState::PrometheusText(double now_s) const {
  // Families in order, each its HELP and TYPE lines then all its samples (the format wants a
  // family's samples together).
  std::vector<std::string> order;
  std::map<std::string, std::string> text;
  const auto sample = [&](const char* name, const char* type, const char* help,
                          const std::string& labels, double v) {
    auto [it, fresh] = text.try_emplace(name);
    if (fresh) {
      order.push_back(name);
      it->second = fmt::format("# HELP {} {}\n# TYPE {} {}\n", name, help, name, type);
    }
    it->second += fmt::format("{}{{{}}} {}\n", name, labels, PromNum(v));
  };
  const auto labels = [](const std::string& run, const char* role, const std::string& extra = "") {
    return fmt::format("run=\"{}\",role=\"{}\"{}", PromLabel(run), role, extra);
  };
  constexpr const char* kUp = "1 while the process has published within the last 3 s";
  for (const auto& [id, r] : runs_) {
    sample("skysep_episodes_total", "counter",
           "Episodes reported by the actors since the monitor started", labels(id, "actor"),
           static_cast<double>(r.episodes_total));
    if (!r.episodes.empty()) {
      const Means m = LastMeans(r.episodes, 100);
      sample("skysep_last100_reward", "gauge", "Mean reward of the last 100 episodes",
             labels(id, "actor"), m.reward);
      sample("skysep_last100_intrusions", "gauge", "Mean intrusions of the last 100 episodes",
             labels(id, "actor"), m.intrusions);
      sample("skysep_last100_drift_degrees", "gauge", "Mean drift of the last 100 episodes",
             labels(id, "actor"), m.drift_deg);
    }
    for (const auto& [name, a] : r.actors) {
      const std::string l = labels(id, "actor", fmt::format(",sender=\"{}\"", PromLabel(name)));
      sample("skysep_up", "gauge", kUp, l, a.seen.silent(now_s) ? 0 : 1);
      if (!a.status) continue;
      sample("skysep_actor_transitions_per_second", "gauge",
             "Agent transitions an actor sends per second", l, a.status->transitions_per_s());
      sample("skysep_actor_held_fraction", "gauge",
             "Fraction of an actor's time held back by the replay", l, a.status->held_fraction());
      sample("skysep_actor_episodes_total", "counter", "Episodes an actor has finished", l,
             static_cast<double>(a.status->episodes()));
    }
    if (r.replay) {
      const std::string l = labels(id, "replay");
      const pb::ReplayStatus& s = *r.replay;
      sample("skysep_up", "gauge", kUp, l, r.replay_seen.silent(now_s) ? 0 : 1);
      sample("skysep_replay_transitions", "gauge", "Agent transitions held by the replay", l,
             static_cast<double>(s.transitions()));
      sample("skysep_replay_inserted_transitions_total", "counter",
             "Agent transitions ever inserted", l, static_cast<double>(s.inserted_transitions()));
      sample("skysep_replay_inserts_per_second", "gauge", "Agent transitions inserted per second",
             l, s.inserts_per_s());
      sample("skysep_replay_samples_per_insert", "gauge", "Samples per insert, last interval", l,
             s.inserts_per_s() > 0 ? s.samples_per_s() / s.inserts_per_s() : 0);
    }
    for (const auto& [rank, s] : r.learners) {
      const std::string l = labels(id, "learner", fmt::format(",rank=\"{}\"", rank));
      sample("skysep_up", "gauge", kUp, l, r.learners_seen.at(rank).silent(now_s) ? 0 : 1);
      sample("skysep_learner_episodes", "gauge", "Episodes the learner has logged in the run", l,
             static_cast<double>(s.episodes()));
      sample("skysep_learner_updates_total", "counter", "SAC updates of the run", l,
             static_cast<double>(s.updates()));
      sample("skysep_learner_updates_per_second", "gauge", "Updates per second, last interval", l,
             s.updates_per_s());
      sample("skysep_learner_wait_fraction", "gauge", "Fraction of wall time waiting for batches",
             l, s.wait_fraction());
      sample("skysep_learner_policy_lag_updates", "gauge",
             "Updates between the sampled data's policy and the current one", l, s.policy_lag());
      sample("skysep_learner_collective_fraction", "gauge", "Fraction of wall time in collectives",
             l, s.collective_fraction());
    }
  }
  std::string out;
  for (const std::string& name : order) out += text[name];
  return out;
}

}  // namespace skysep::monitor
