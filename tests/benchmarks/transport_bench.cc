// Throughput of skysep's transport (protobuf in the DDS envelope, validated on arrival) for the
// two heavy messages: step batches as an actor publishes them and the learner's weights.
// Two processes, like ddsperf's pub and sub (transport_bench.sh runs both and ddsperf):
//   transport_bench sub --kind steps|weights --domain D --seconds S [--security DIR]
//   transport_bench pub --kind steps|weights --domain D --seconds S [--security DIR]
// With --security, both run DDS Security with the credentials in DIR
// (deploy/security/make-credentials.sh DIR --partition bench), as the roles that use each topic.
// `pub` prints the payload size; `sub` prints messages/s and MB/s over the seconds after the
// first message.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <optional>
#include <string>
#include <thread>

#include "common/dds_transport.h"
#include "runtime/graph.h"
#include "common/nets/networks.h"
#include "common/nets/weights.h"
#include "proto/wire.pb.h"

namespace {

using namespace skysep;
using Clock = std::chrono::steady_clock;

// A step batch as the default actor sends it: 4 envs x 20 aircraft (wire::kStateFloats = 6
// floats per aircraft, 2 actions, 1 reward).
pb::StepBatch MakeSteps() {
  pb::StepBatch b;
  for (int e = 0; e < 4; ++e) {
    pb::StepRecord* r = b.add_records();
    r->set_actor_id(1);
    r->set_env_id(e);
    r->set_episode(7);
    r->set_step_index(42);
    r->set_policy_version(1234);
    r->set_num_aircraft(20);
    for (int k = 0; k < 20 * 6; ++k) r->add_state(0.001f * k + e);
    for (int k = 0; k < 40; ++k) r->add_action(0.01f * k);
    for (int k = 0; k < 20; ++k) r->add_reward(-0.1f * k);
  }
  return b;
}

pb::Weights MakeWeights() {
  nets::NetSpec spec;  // the default architecture (rel-fnn) at hidden 256
  nets::Actor actor(spec);
  pb::Weights w;
  w.set_version(1);
  w.set_blob(nets::ExportActorWeights(actor));
  return w;
}

// The participant of a benchmark process: DDS Security as `role` when `security_dir` is set.
dds::Participant Join(int domain, const std::string& security_dir, const std::string& role) {
  std::optional<dds::Credentials> cred;
  if (!security_dir.empty()) cred = dds::Credentials{security_dir, role};
  return dds::Participant(domain, "", dds::kDefaultMaxSampleBytes, cred);
}

template <class M>
int Sub(int domain, const std::string& topic, dds::TopicKind kind, double seconds,
        const std::string& security_dir, const std::string& role) {
  dds::Participant p = Join(domain, security_dir, role);
  dds::DdsSubscriber<M> sub(p, topic, kind, "bench");
  int64_t n = 0, bytes = 0, takes = 0;
  Clock::time_point first{};
  const auto give_up = Clock::now() + std::chrono::seconds(30);
  while (true) {
    ++takes;
    for (const auto& r : sub.Take(std::chrono::milliseconds(100))) {
      if (n == 0) first = Clock::now();
      ++n;
      bytes += static_cast<int64_t>(r.message.ByteSizeLong());
    }
    if (n == 0 && Clock::now() > give_up) {
      std::fprintf(stderr, "transport_bench sub: nothing arrived in 30 s\n");
      return 1;
    }
    if (n > 0 && std::chrono::duration<double>(Clock::now() - first).count() >= seconds) break;
  }
  const double s = std::chrono::duration<double>(Clock::now() - first).count();
  std::printf(
      "skysep %s: %lld messages in %.2f s: %.0f msg/s, %.1f MB/s, %.1f per take, "
      "dropped %lld, gaps %lld\n",
      topic.c_str(), static_cast<long long>(n), s, n / s, bytes / s / 1e6,
      static_cast<double>(n) / static_cast<double>(takes),
      static_cast<long long>(sub.stats().dropped()), static_cast<long long>(sub.stats().gaps));
  return 0;
}

template <class M>
int Pub(int domain, const std::string& topic, dds::TopicKind kind, double seconds, double rate,
        const M& m, const std::string& security_dir, const std::string& role) {
  dds::Participant p = Join(domain, security_dir, role);
  dds::DdsPublisher<M> pub(p, topic, kind, "bench", "bench-pub");
  if (!pub.writer().WaitForReaders(1, std::chrono::seconds(10))) {
    std::fprintf(stderr, "transport_bench pub: no subscriber in 10 s\n");
    return 1;
  }
  std::printf("payload %zu bytes\n", m.ByteSizeLong());
  std::fflush(stdout);
  const auto end = Clock::now() + std::chrono::duration<double>(seconds);
  int64_t n = 0;
  const auto start = Clock::now();
  while (Clock::now() < end) {
    // Paced at `rate` messages/s when given (0: as fast as possible), in bursts of 100.
    if (rate > 0 && n % 100 == 0) {
      std::this_thread::sleep_until(start + std::chrono::duration<double>(n / rate));
    }
    pub.Publish(m);
    ++n;
  }
  std::printf("published %lld\n", static_cast<long long>(n));
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::string mode = argc > 1 ? argv[1] : "", kind = "steps", security;
  int domain = 110;
  double seconds = 5, rate = 0;
  for (int i = 2; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--kind"))
      kind = argv[i + 1];
    else if (!std::strcmp(argv[i], "--domain"))
      domain = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--seconds"))
      seconds = std::atof(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--rate"))
      rate = std::atof(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--security"))
      security = argv[i + 1];
  }
  if ((mode != "pub" && mode != "sub") || (kind != "steps" && kind != "weights")) {
    std::fprintf(stderr,
                 "usage: transport_bench pub|sub --kind steps|weights [--domain D] [--seconds S] "
                 "[--rate MSG_PER_S] [--security DIR]\n");
    return 2;
  }
  // Weights use keep-all here too, so every message counts, as ddsperf -k all does.
  const auto k = skysep::dds::TopicKind::kData;
  // The run's topic names, so that the run's permissions apply.
  if (kind == "steps") {
    return mode == "sub"
               ? Sub<pb::StepBatch>(domain, runtime::kSteps.Name(), k, seconds, security, "replay")
               : Pub(domain, runtime::kSteps.Name(), k, seconds, rate, MakeSteps(), security,
                     "actor");
  }
  return mode == "sub"
             ? Sub<pb::Weights>(domain, runtime::kWeights.Name(), k, seconds, security, "actor")
             : Pub(domain, runtime::kWeights.Name(), k, seconds, rate, MakeWeights(), security,
                   "learner");
}
