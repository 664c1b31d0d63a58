// What the DDS adapter refuses at start-up: a domain whose ports other processes hold (named as
// such, not as a bare "Error"), and a secured participant on which access control is not in
// force (the probe must tell a secured participant from a plain one).
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "common/dds.h"
#include "common/error.h"
#include "tests/integration/test_domains.h"
#include "tests/testing/util.h"

namespace skysep::dds {
namespace {

namespace fs = std::filesystem;

TEST(DdsGuardTest, TheBuiltInConfigurationHasTheIndexLimitTheDiagnosisAssumes) {
  EXPECT_NE(LoopbackConfigXml().find("<MaxAutoParticipantIndex>" +
                                     std::to_string(kLoopbackMaxParticipantIndex) + "<"),
            std::string::npos);
}

TEST(DdsGuardTest, ADomainWhosePortsAreTakenIsNamedAsSuch) {
  const int domain = testing::kDomainDdsBlocked;
  const int first = kPortBase + kDomainGain * domain + 10;
  const std::vector<int> fds = testing::BindUdpPorts(first, 2 * (kLoopbackMaxParticipantIndex + 1));
  try {
    Participant p(domain, "");
    ADD_FAILURE() << "a participant was made on a domain whose ports are all taken";
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("UDP ports " + std::to_string(first) + "-" +
                        std::to_string(first + 2 * (kLoopbackMaxParticipantIndex + 1) - 1)),
              std::string::npos)
        << what;
    EXPECT_NE(what.find("already bound by other processes"), std::string::npos) << what;
    EXPECT_NE(what.find("transport.domain_id"), std::string::npos) << what;
  }
  for (int fd : fds) close(fd);
  Participant p(domain, "");  // free again: it works
}

// An auto domain skips one that another process holds (a run already on it) or that another
// start has just claimed (its processes not up yet), and wraps.
TEST(DdsGuardTest, TheFirstFreeDomainSkipsOneThatIsHeldOrClaimed) {
  const int held = testing::kDomainDomainChoiceHeld, next = testing::kDomainDomainChoiceFree;
  ASSERT_EQ(next, held + 1);
  EXPECT_EQ(FirstFreeDomain(held, held, next).domain_id(), held);
  {
    Participant other(held, "");  // a run on `held`
    EXPECT_EQ(FirstFreeDomain(held, held, next).domain_id(), next);
    EXPECT_EQ(FirstFreeDomain(next, held, next).domain_id(), next);
    Participant third(next, "");
    EXPECT_EQ(FirstFreeDomain(held, held, next).domain_id(), held) << "all taken: the start";
  }
  {
    const DomainClaim first = FirstFreeDomain(held, held, next);
    EXPECT_EQ(first.domain_id(), held);
    // Another process starting at the same moment, before any participant is up.
    const pid_t pid = fork();
    if (pid == 0) std::_Exit(FirstFreeDomain(held, held, next).domain_id() == next ? 0 : 1);
    int status = 0;
    ASSERT_EQ(waitpid(pid, &status, 0), pid);
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "the claimed domain was taken";
  }
  EXPECT_EQ(FirstFreeDomain(held, held, next).domain_id(), held) << "released";
}

TEST(DdsGuardTest, TheAccessControlProbeTellsASecuredParticipantFromAPlainOne) {
  {
    Participant plain(testing::kDomainDdsGuardPlain, "");
    EXPECT_FALSE(AccessControlInForce(plain));
  }
  const fs::path dir = fs::temp_directory_path() / ("skysep_guard_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const std::string make = std::string("bash '") + SKYSEP_SOURCE_DIR +
                           "/deploy/security/make-credentials.sh' '" + dir.string() +
                           "' --domain " + std::to_string(testing::kDomainDdsGuardSecure) +
                           " > /dev/null";
  ASSERT_EQ(std::system(make.c_str()), 0) << make;
  {
    // Made with credentials, it checked the probe itself; the probe still holds after.
    Participant secured(testing::kDomainDdsGuardSecure, "", kDefaultMaxSampleBytes,
                        Credentials{dir.string(), "actor"});
    EXPECT_TRUE(AccessControlInForce(secured));
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace skysep::dds
