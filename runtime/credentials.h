// DDS Security for the runtime's processes: which credentials a process of a run uses, created
// on first use for the run's own CA (deploy/security/make-credentials.sh, embedded).
#pragma once

#include <optional>
#include <string>

#include "common/dds.h"
#include "proto/config.pb.h"

namespace skysep::runtime {

// The credentials of `role` (learner, replay, actor, monitor) for run `run_id` of `config`:
// transport.security_dir when set (it must hold complete credentials), else <out_dir>/<run_id>/
// security, created there under a lock by whichever process of the run comes first. nullopt
// with transport.security: off (logged as a warning once per process). Throws Error naming the
// field or the openssl failure.
std::optional<dds::Credentials> RunCredentials(const pb::Config& config, const std::string& run_id,
                                               const std::string& role);

}  // namespace skysep::runtime
