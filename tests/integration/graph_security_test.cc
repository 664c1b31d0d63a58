// DDS Security enforces the run graph: with the credentials make-credentials.sh makes, each role
// can open exactly the endpoints runtime/graph.h gives it, and DDS refuses every other one (the
// endpoints are made raw here, past runtime::OpenWriter's own check).
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "common/dds.h"
#include "common/error.h"
#include "runtime/endpoints.h"
#include "runtime/graph.h"
#include "tests/integration/test_domains.h"

namespace skysep::runtime {
namespace {

namespace fs = std::filesystem;

// The run's credentials, made by the project's script in a fresh directory named by `tag`.
fs::path MakeCredentials(const std::string& tag) {
  const fs::path dir =
      fs::temp_directory_path() / ("skysep_" + tag + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const std::string make =
      std::string("bash '") + SKYSEP_SOURCE_DIR + "/deploy/security/make-credentials.sh' '" +
      dir.string() + "' --domain " + std::to_string(testing::kDomainGraphSecurity) + " > /dev/null";
  EXPECT_EQ(std::system(make.c_str()), 0) << make;
  return dir;
}

TEST(GraphSecurityTest, DdsSecurityRefusesEveryEndpointOutsideTheGraphsEdges) {
  const fs::path dir = MakeCredentials("graph");
  ASSERT_FALSE(HasFailure());
  int allowed = 0, refused = 0;
  for (Role role : kRoles) {
    dds::Participant p(testing::kDomainGraphSecurity, "", dds::kDefaultMaxSampleBytes,
                       dds::Credentials{dir.string(), std::string(RoleName(role))});
    for (const TopicInfo& t : kTopics) {
      std::vector<std::string> names{std::string(t.name)};
      if (t.per_rank) names.push_back(std::string(t.name) + "/2");  // learner rank 2's
      for (const std::string& name : names) {
        for (bool publish : {true, false}) {
          const bool edge = (publish ? t.publishers : t.readers).Has(role);
          std::unique_ptr<dds::EnvelopeWriter> w;
          std::unique_ptr<dds::EnvelopeReader> r;
          try {
            if (publish) {
              w = std::make_unique<dds::EnvelopeWriter>(p, name, t.kind, "graph-test",
                                                        std::string(RoleName(role)));
            } else {
              r = std::make_unique<dds::EnvelopeReader>(p, name, t.kind, "graph-test");
            }
            EXPECT_TRUE(edge) << RoleName(role) << (publish ? " published " : " read ") << name
                              << ": DDS Security let a role outside the graph's edges through";
            ++allowed;
          } catch (const Error& e) {
            EXPECT_FALSE(edge) << RoleName(role) << (publish ? " publishing " : " reading ") << name
                               << " was refused: " << e.what();
            ++refused;
          }
        }
      }
    }
  }
  EXPECT_GT(allowed, 0);
  EXPECT_GT(refused, 0);
  fs::remove_all(dir);
}

// The role openers the processes use open nothing DDS Security refuses.
TEST(GraphSecurityTest, EveryRoleOpenerIsWithinItsPermissions) {
  const fs::path dir = MakeCredentials("open");
  ASSERT_FALSE(HasFailure());
  const auto join = [&](Role role) {
    return std::make_unique<dds::Participant>(
        testing::kDomainGraphSecurity, "", dds::kDefaultMaxSampleBytes,
        dds::Credentials{dir.string(), std::string(RoleName(role))});
  };
  // One identity per domain in a process at a time (Cyclone's configuration is per domain).
  const wire::RunLimits limits;
  const auto opens = [&](Role role, const auto& open) {
    try {
      auto p = join(role);
      DdsBus bus(*p, "graph-test", limits);
      open(bus);
    } catch (const Error& e) {
      ADD_FAILURE() << "the " << RoleName(role)
                    << " role's opener opened what its permissions refuse: " << e.what();
    }
  };
  opens(Role::kActor, [](DdsBus& b) { auto a = OpenActor(b, 0, /*trajectories=*/true); });
  opens(Role::kReplay, [](DdsBus& b) { auto r = OpenReplay(b, /*num_learners=*/3); });
  opens(Role::kLearner, [](DdsBus& b) {
    auto l0 = OpenLearner(b, 0, /*statuses=*/true);
    auto l2 = OpenLearner(b, 2, /*statuses=*/true);
    auto s0 = OpenLearnerStore(b, 0);
    auto s2 = OpenLearnerStore(b, 2);
  });
  opens(Role::kMonitor, [](DdsBus& b) { auto m = OpenMonitor(b); });
  fs::remove_all(dir);
}

}  // namespace
}  // namespace skysep::runtime
