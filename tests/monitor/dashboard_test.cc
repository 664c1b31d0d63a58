#include "monitor/dashboard.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstdio>
#include <vector>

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

// DNS rebinding: a page of someone else's whose name resolves to this machine sends its own
// name as Host; only this dashboard's names are answered.
TEST_F(DashboardTest, OnlyRequestsForThisDashboardsNameAreAnswered) {
  Open();
  const std::string port = std::to_string(dashboard_->port());
  for (const std::string host : {"evil.example:" + port, std::string("evil.example"),
                                 "127.0.0.1.nip.io:" + port, "10.0.0.7:" + port}) {
    auto r = Get("/api/runs", {{"Host", host}});
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, 421) << host;
    EXPECT_EQ(r->body.find("run-a"), std::string::npos);
  }
  for (const std::string host :
       {"localhost:" + port, "127.0.0.1:" + port, std::string("127.0.0.1"), "[::1]:" + port}) {
    auto r = Get("/api/runs", {{"Host", host}});
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, 200) << host;
  }
}

// 40 clients that send a request's first bytes and then nothing hold no worker for long: a
// normal request still gets its answer.
TEST_F(DashboardTest, SlowClientsDoNotLockTheOthersOut) {
  Open();
  std::vector<int> slow;
  for (int i = 0; i < 40; ++i) {
    const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<uint16_t>(dashboard_->port()));
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    ASSERT_EQ(::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
    ASSERT_EQ(::send(fd, "GET / HTTP/1.1\r\nHo", 18, 0), 18);
    slow.push_back(fd);
  }
  client_->set_read_timeout(10, 0);
  auto r = Get("/api/runs");
  ASSERT_TRUE(r) << "a normal request was starved by 40 slow clients";
  EXPECT_EQ(r->status, 200);
  for (const int fd : slow) ::close(fd);
}

// Strings from the bus are text on the page, never markup: a run id that is not a run id is
// dropped before it reaches any view, and another string (here a learner's precision, fed past
// the wire checks) is shown escaped. In Debian's Chromium, headless.
TEST_F(DashboardTest, HostileStringsAreShownAsTextInABrowser) {
  const std::string chromium = "/usr/bin/chromium";
  if (::access(chromium.c_str(), X_OK) != 0) GTEST_SKIP() << "Debian's chromium is not installed";
  Open();
  const std::string hostile = "<img src=x onerror=\"document.title='pwned'\">";
  {
    std::lock_guard<std::mutex> lock(mu_);
    pb::EpisodeReport e;
    state_.OnEpisode(hostile, "actor-0", e, Clock::now());
    state_.OnEpisode("run-b", "actor-<b>0</b>", e, Clock::now());
    pb::LearnerStatus l;
    l.set_precision(hostile);
    state_.OnLearnerStatus("run-a", l, Clock::now());
    EXPECT_EQ(state_.refused_names(), 2);
  }
  auto runs = Get("/api/runs");
  ASSERT_TRUE(runs);
  EXPECT_EQ(runs->body, "{\"runs\":[\"run-a\"]}");
  auto metrics = Get("/metrics");
  ASSERT_TRUE(metrics);
  EXPECT_EQ(metrics->body.find("<img"), std::string::npos);
  const std::string cmd = chromium +
                          " --headless --no-sandbox --disable-gpu --virtual-time-budget=4000 "
                          "--dump-dom 'http://127.0.0.1:" +
                          std::to_string(dashboard_->port()) + "/?run=run-a' 2>/dev/null";
  FILE* p = ::popen(cmd.c_str(), "r");
  ASSERT_NE(p, nullptr);
  std::string dom;
  char buf[4096];
  for (size_t n; (n = std::fread(buf, 1, sizeof buf, p)) > 0;) dom.append(buf, n);
  ::pclose(p);
  ASSERT_NE(dom.find("learner precision"), std::string::npos) << "the page did not render";
  EXPECT_NE(dom.find("&lt;img src=x onerror="), std::string::npos) << "not shown as text";
  EXPECT_EQ(dom.find("<img src=\"x\""), std::string::npos) << "markup from the bus ran";
  EXPECT_EQ(dom.find("pwned</title>"), std::string::npos);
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
