// libFuzzer target: every topic's decode-and-check path. Byte 0 picks the sender name, byte 1
// the topic; the rest is the payload. A step batch that passes its check goes into a replay
// service (per-record checks, the table) and is sampled from, as the replay process does; an
// episode, status or trajectory that passes goes into a monitor's state, which then writes its
// JSON and /metrics, as the dashboard does.
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <string>

#include "common/wire_checks.h"
#include "monitor/run_state.h"
#include "replay/service.h"
#include "tests/fuzz/fuzz_common.h"

namespace {
using namespace skysep;

template <class M, class Check>
void ParseAndCheck(const uint8_t* data, size_t size, const Check& check) {
  M m;
  if (m.ParseFromArray(data, static_cast<int>(size))) (void)check(m);
}

// Parses, checks and, when the check passes, hands the message to `use`.
template <class M, class Check, class Use>
void ParseCheckUse(const uint8_t* data, size_t size, const Check& check, const Use& use) {
  M m;
  if (m.ParseFromArray(data, static_cast<int>(size)) && check(m).empty()) use(m);
}

monitor::MonitorState& Monitor() {
  static monitor::MonitorState* s = new monitor::MonitorState();
  return *s;
}

void Show() {
  const auto now = monitor::Clock::now();
  const double t = Monitor().SecondsAt(now);
  (void)Monitor().RunJson("fuzz", t, 0);
  (void)Monitor().AirspaceJson("fuzz");
  (void)Monitor().PrometheusText(t);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 2) return 0;
  static const wire::RunLimits limits = wire::RunLimitsFor(fuzz::SmallRun());
  static replay::ReplayService* service = [] {
    pb::ReplayConfig rc;
    rc.set_capacity_transitions(4000);
    rc.set_min_size_transitions(8);
    return new replay::ReplayService(rc, limits.record, 1, 0);
  }();
  static const char* const kSenders[] = {"learner", "replay", "actor-0", "actor-1", "mallory"};
  const std::string sender = kSenders[data[0] % 5];
  const uint8_t* p = data + 2;
  const size_t n = size - 2;
  const auto now = monitor::Clock::now();
  switch (data[1] % 13) {
    case 0: {
      pb::StepBatch m;
      if (m.ParseFromArray(p, static_cast<int>(n)) &&
          wire::CheckStepBatch(m, sender, limits).empty()) {
        service->InsertNow(m);
        using std::chrono::milliseconds;
        (void)service->Sample(pb::JOINT_STEPS, 4, milliseconds(0));
        (void)service->Sample(pb::AGENT_ROWS, 4, milliseconds(0));
      }
      break;
    }
    case 1:
      ParseAndCheck<pb::BatchRequest>(
          p, n, [&](const auto& m) { return wire::CheckBatchRequest(m, sender, limits); });
      break;
    case 2:
      ParseAndCheck<pb::SampledBatch>(
          p, n, [&](const auto& m) { return wire::CheckSampledBatch(m, sender, limits); });
      break;
    case 3:
      ParseCheckUse<pb::EpisodeReport>(
          p, n, [&](const auto& m) { return wire::CheckEpisodeReport(m, sender, limits); },
          [&](const auto& m) {
            Monitor().OnEpisode("fuzz", sender, m, now);
            Show();
          });
      break;
    case 4:
      ParseAndCheck<pb::Weights>(p, n,
                                 [&](const auto& m) { return wire::CheckWeights(m, sender); });
      break;
    case 5:
      ParseAndCheck<pb::RunControl>(
          p, n, [&](const auto& m) { return wire::CheckRunControl(m, sender); });
      break;
    case 6:
      ParseAndCheck<pb::InsertPermit>(
          p, n, [&](const auto& m) { return wire::CheckInsertPermit(m, sender); });
      break;
    case 7:
      ParseCheckUse<pb::ReplayStatus>(
          p, n, [&](const auto& m) { return wire::CheckReplayStatus(m, sender); },
          [&](const auto& m) {
            Monitor().OnReplayStatus("fuzz", m, now);
            Show();
          });
      break;
    case 8:
      ParseCheckUse<pb::LearnerStatus>(
          p, n, [&](const auto& m) { return wire::CheckLearnerStatus(m, sender); },
          [&](const auto& m) {
            Monitor().OnLearnerStatus("fuzz", m, now);
            Show();
          });
      break;
    case 9:
      ParseCheckUse<pb::ActorStatus>(
          p, n, [&](const auto& m) { return wire::CheckActorStatus(m, sender, limits); },
          [&](const auto& m) {
            Monitor().OnActorStatus("fuzz", sender, m, now);
            Show();
          });
      break;
    case 10:
      ParseCheckUse<pb::EpisodeTrajectory>(
          p, n, [&](const auto& m) { return wire::CheckEpisodeTrajectory(m, sender, limits); },
          [&](const auto& m) {
            Monitor().OnTrajectory("fuzz", m, now);
            Show();
          });
      break;
    case 11:
      ParseAndCheck<pb::StoreRequest>(
          p, n, [&](const auto& m) { return wire::CheckStoreRequest(m, sender, limits); });
      break;
    case 12:
      ParseAndCheck<pb::StoreReply>(
          p, n, [&](const auto& m) { return wire::CheckStoreReply(m, sender, limits); });
      break;
  }
  return 0;
}
