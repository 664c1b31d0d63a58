// Test-only DDS domain ids: one per test case, so parallel ctest processes never see each
// other. Production runs use 0..99 (transport.domain_id auto: common/config.h DomainId); tests
// use 100 and up.
#pragma once

namespace skysep::testing {

enum TestDomain : int {
  kDomainDdsSmoke = 100,
  kDomainDdsLateJoiner = 101,
  kDomainDdsPartition = 102,
  kDomainTransportRoundTrip = 103,
  kDomainTransportDrops = 104,
  kDomainRuntimeAllInOne = 105,
  kDomainRuntimeFailover = 106,
  kDomainMultiHost = 107,  // tests/integration/CMakeLists.txt passes it to multihost_test.sh
  kDomainLearningMatch = 108,
  kDomainExperiment = 109,
  kDomainRuntimeSupervision = 110,
  kDomainRuntimeOrphans = 111,
  kDomainRuntimeAlone = 112,
  kDomainTransportForgery = 113,
  kDomainRuntimeHostile = 114,
  kDomainRuntimeHostileSecure = 115,
  kDomainRuntimeResume = 116,
  kDomainRuntimeSnapshot = 121,  // 117-119: the benchmark scripts
  kDomainCliCredentials = 122,
  kDomainRuntimeSignal = 123,
  // Data-parallel learners: each case's rendezvous port is derived from its domain.
  kDomainDataParallelEqual = 124,
  kDomainDataParallelVote = 125,
  kDomainDataParallelLost = 126,
  kDomainRuntimeTwoLearners = 127,
  kDomainRuntimeLearnerKilled = 128,
  kDomainDataParallelChecksum = 129,
  kDomainDashboardBrowser = 130,  // tests/monitor/CMakeLists.txt passes it to the browser test
  kDomainDdsBlocked = 131,
  kDomainDdsGuardPlain = 132,
  kDomainDdsGuardSecure = 133,
  kDomainRuntimeBlocked = 134,
  kDomainSoak = 135,          // tests/integration/CMakeLists.txt passes it to soak.sh
  kDomainLeaseStarved = 136,  // the same, to lease_test.sh
  kDomainLeaseStopped = 137,
  kDomainGraphSecurity = 138,
  kDomainDomainChoiceHeld = 139,
  kDomainDomainChoiceFree = 140,
};

}  // namespace skysep::testing
