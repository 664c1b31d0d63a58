// The run graph and its derived copies: every topic is used both ways, the typed handles name
// their proto messages, and the permissions script and the docs' tables are the graph's.
#include "runtime/graph.h"

#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "proto/status.pb.h"
#include "proto/wire.pb.h"
#include "runtime/bus.h"

namespace skysep::runtime {
namespace {

std::string Read(const std::string& relative) {
  std::ifstream in(std::string(SKYSEP_SOURCE_DIR) + "/" + relative);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(RunGraphTest, EveryTopicHasAPublisherAndAReaderAndOneName) {
  std::set<std::string_view> names;
  for (const TopicInfo& t : kTopics) {
    EXPECT_FALSE(t.publishers.empty()) << t.name << " has no publisher role";
    EXPECT_FALSE(t.readers.empty()) << t.name << " has no reader role";
    EXPECT_EQ(t.name.substr(0, 7), "skysep/") << t.name;
    EXPECT_TRUE(names.insert(t.name).second) << t.name << " declared twice";
  }
  for (Role r : kRoles) {
    bool reads = false;
    for (const TopicInfo& t : kTopics) reads = reads || t.readers.Has(r);
    EXPECT_TRUE(reads) << RoleName(r) << " reads nothing";
  }
}

template <class M>
void ExpectNames(const Topic<M>& t, std::set<std::string_view>* seen) {
  EXPECT_EQ(t.info.message, M::descriptor()->name()) << t.info.name;
  seen->insert(t.info.name);
}

TEST(RunGraphTest, EachTypedTopicNamesItsProtoMessageAndEveryTopicHasOne) {
  std::set<std::string_view> seen;
  ExpectNames(kSteps, &seen);
  ExpectNames(kEpisodes, &seen);
  ExpectNames(kWeights, &seen);
  ExpectNames(kBatchRequests, &seen);
  ExpectNames(kBatches, &seen);
  ExpectNames(kControl, &seen);
  ExpectNames(kPermit, &seen);
  ExpectNames(kReplayStatus, &seen);
  ExpectNames(kLearnerStatus, &seen);
  ExpectNames(kActorStatus, &seen);
  ExpectNames(kTrajectories, &seen);
  ExpectNames(kLearnerStore, &seen);
  ExpectNames(kLearnerStoreReply, &seen);
  EXPECT_EQ(seen.size(), kTopics.size());
}

TEST(RunGraphTest, PerRankTopicsAndSenderNames) {
  EXPECT_EQ(kBatches.Name(0), "skysep/batches");
  EXPECT_EQ(kBatches.Name(2), "skysep/batches/2");
  EXPECT_EQ(kWeights.Name(2), "skysep/weights") << "not a per-rank topic";
  EXPECT_EQ(SenderName(Role::kActor, 7), "actor-7");
  EXPECT_EQ(SenderName(Role::kReplay), "replay");
  for (Role r : kRoles) EXPECT_EQ(RoleNamed(RoleName(r)), r);
  EXPECT_EQ(RoleNamed("mallory"), std::nullopt);
}

TEST(RunGraphTest, ARoleOpensOnlyItsOwnEdges) {
  EXPECT_EQ(CheckEdge(Role::kActor, kSteps.info, /*publish=*/true), "");
  EXPECT_EQ(CheckEdge(Role::kActor, kWeights.info, /*publish=*/true),
            "the actor role does not publish skysep/weights (runtime/graph.h)");
  EXPECT_EQ(CheckEdge(Role::kMonitor, kSteps.info, /*publish=*/false),
            "the monitor role does not read skysep/steps (runtime/graph.h)");
  EXPECT_THROW(RequireEdge(Role::kReplay, kWeights.info, true), Error);
}

// What deploy/security/make-credentials.sh grants, parsed from its lines.
std::map<std::string, std::pair<std::set<std::string>, std::set<std::string>>> ParseGrants(
    const std::string& text) {
  std::map<std::string, std::pair<std::set<std::string>, std::set<std::string>>> out;
  const std::regex line(R"re(^\s*grant (\w+) "([^"]*)" "([^"]*)"\s*$)re");
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);) {
    std::smatch m;
    if (!std::regex_match(l, m, line)) continue;
    auto& [pub, read] = out[m[1]];
    std::istringstream p(m[2]), r(m[3]);
    for (std::string t; p >> t;) pub.insert("skysep/" + t);
    for (std::string t; r >> t;) read.insert("skysep/" + t);
  }
  return out;
}

TEST(RunGraphTest, ThePermissionsGrantExactlyTheGraphsEdges) {
  const std::string script = Read("deploy/security/make-credentials.sh");
  EXPECT_NE(script.find(GrantLines()), std::string::npos)
      << "deploy/security/make-credentials.sh's grants are not the graph's; replace them with "
         "the output of `skysep topics --as grants`:\n"
      << GrantLines();
  const auto grants = ParseGrants(script);
  ASSERT_EQ(grants.size(), kRoles.size());
  for (Role r : kRoles) {
    std::set<std::string> pub, read;
    for (const TopicInfo& t : kTopics) {
      for (std::string name : {std::string(t.name), t.per_rank ? std::string(t.name) + "/*" : ""}) {
        if (name.empty()) continue;
        if (t.publishers.Has(r)) pub.insert(name);
        if (t.readers.Has(r)) read.insert(name);
      }
    }
    const auto it = grants.find(std::string(RoleName(r)));
    ASSERT_NE(it, grants.end()) << RoleName(r);
    EXPECT_EQ(it->second.first, pub) << RoleName(r) << " publishes";
    EXPECT_EQ(it->second.second, read) << RoleName(r) << " reads";
  }
}

TEST(RunGraphTest, TheDocsTopicTablesAreTheGraphs) {
  EXPECT_NE(Read("README.md").find(TopicTableMarkdown()), std::string::npos)
      << "README.md's topic table is not the graph's; replace it with `skysep topics`:\n"
      << TopicTableMarkdown();
  EXPECT_NE(Read("docs/security.md").find(RoleTableMarkdown()), std::string::npos)
      << "docs/security.md's role table is not the graph's; replace it with `skysep topics --as "
         "roles`:\n"
      << RoleTableMarkdown();
}

}  // namespace
}  // namespace skysep::runtime
