#include "monitor/dashboard.h"

#include <gtest/gtest.h>
#include <httplib.h>

#include "common/error.h"

namespace skysep::monitor {
namespace {

class DashboardTest : public ::testing::Test {
 protected:
  void Open(const std::string& token = "") {
    DashboardOptions o;
    o.port = 0;
    o.token = token;
    dashboard_ = std::make_unique<Dashboard>(&state_, &mu_, o);
    dashboard_->Start();
    client_ = std::make_unique<httplib::Client>("127.0.0.1", dashboard_->port());
    client_->set_connection_timeout(5);
    pb::EpisodeReport e;
    e.set_reward(-4);
    std::lock_guard<std::mutex> lock(mu_);
    state_.OnEpisode("run-a", "actor-0", e, Clock::now());
  }
  httplib::Result Get(const std::string& path, const httplib::Headers& h = {}) {
    return client_->Get(path, h);
  }

  std::mutex mu_;
  MonitorState state_;
  std::unique_ptr<Dashboard> dashboard_;
  std::unique_ptr<httplib::Client> client_;
};

TEST_F(DashboardTest, ServesThePageTheApiAndMetrics) {
  Open();
  auto page = Get("/");
  ASSERT_TRUE(page);
  EXPECT_EQ(page->status, 200);
  EXPECT_NE(page->body.find("<title>skysep monitor</title>"), std::string::npos);
  EXPECT_EQ(page->body.find("http://"), std::string::npos)
      << "the page must load nothing from elsewhere";
  EXPECT_EQ(page->body.find("https://"), std::string::npos);
  auto runs = Get("/api/runs");
  ASSERT_TRUE(runs);
  EXPECT_EQ(runs->body, "{\"runs\":[\"run-a\"]}");
  auto run = Get("/api/run?id=run-a&since=0");
  ASSERT_TRUE(run);
  EXPECT_EQ(run->status, 200);
  EXPECT_NE(run->body.find("\"episodes_total\":1"), std::string::npos) << run->body;
  auto metrics = Get("/metrics");
  ASSERT_TRUE(metrics);
  EXPECT_EQ(metrics->get_header_value("Content-Type"), "text/plain; version=0.0.4; charset=utf-8");
  EXPECT_NE(metrics->body.find("skysep_episodes_total{run=\"run-a\",role=\"actor\"} 1"),
            std::string::npos);
}

TEST_F(DashboardTest, BadRequestsAreRefusedClearly) {
  Open();
  auto bad_id = Get("/api/run?id=../../etc");
  ASSERT_TRUE(bad_id);
  EXPECT_EQ(bad_id->status, 400);
  EXPECT_NE(bad_id->body.find("must be a run id"), std::string::npos);
  auto unknown = Get("/api/run?id=nope");
  ASSERT_TRUE(unknown);
  EXPECT_EQ(unknown->status, 404);
  EXPECT_NE(unknown->body.find("no run 'nope'"), std::string::npos);
  auto since = Get("/api/run?id=run-a&since=-3");
  ASSERT_TRUE(since);
  EXPECT_EQ(since->status, 400);
  auto air = Get("/api/airspace?id=run-a");
  ASSERT_TRUE(air);
  EXPECT_EQ(air->status, 404);
  for (const char* path :
       {"/../etc/passwd", "/etc/passwd", "/%2e%2e/%2e%2e/etc/passwd", "/api", "/dashboard.html"}) {
    auto r = Get(path);
    ASSERT_TRUE(r) << path;
    EXPECT_EQ(r->status, 404) << path;
    EXPECT_EQ(r->body.find("root:"), std::string::npos) << path;
  }
}

TEST_F(DashboardTest, ATokenIsRequiredOfEveryRequestWhenSet) {
  const std::string token = "0123456789abcdef0123";
  Open(token);
  for (const char* path : {"/", "/api/runs", "/metrics", "/nothing"}) {
    auto r = Get(path);
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, 401) << path;
  }
  auto wrong = Get("/metrics", {{"Authorization", "Bearer 0123456789abcdef0124"}});
  ASSERT_TRUE(wrong);
  EXPECT_EQ(wrong->status, 401);
  auto bearer = Get("/metrics", {{"Authorization", "Bearer " + token}});
  ASSERT_TRUE(bearer);
  EXPECT_EQ(bearer->status, 200);
  auto query = Get("/api/runs?token=" + token);
  ASSERT_TRUE(query);
  EXPECT_EQ(query->status, 200);
}

TEST(DashboardAddressTest, HostAndPortAreChecked) {
  const DashboardOptions o = ParseHttpAddress("--http", "127.0.0.1:8081");
  EXPECT_EQ(o.host, "127.0.0.1");
  EXPECT_EQ(o.port, 8081);
  EXPECT_TRUE(IsLoopback(o.host));
  EXPECT_FALSE(IsLoopback("10.0.0.2"));
  for (const char* bad :
       {"8080", "127.0.0.1", "127.0.0.1:99999", "300.1.1.1:80", "host:80", "127.0.0.1:80x"}) {
    try {
      (void)ParseHttpAddress("--http", bad);
      ADD_FAILURE() << bad << " was accepted";
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ErrorCode::kInvalidArgument);
      EXPECT_NE(std::string(e.what()).find(std::string("--http = '") + bad + "'"),
                std::string::npos)
          << e.what();
    }
  }
}

TEST(DashboardAddressTest, APortInUseIsAClearError) {
  std::mutex mu;
  MonitorState s;
  DashboardOptions o;
  o.port = 0;
  Dashboard a(&s, &mu, o);
  a.Start();
  o.port = a.port();
  Dashboard b(&s, &mu, o);
  try {
    b.Start();
    ADD_FAILURE() << "a second dashboard bound the same port";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kUnavailable);
    EXPECT_NE(std::string(e.what()).find("cannot listen there"), std::string::npos);
  }
}

}  // namespace
}  // namespace skysep::monitor
