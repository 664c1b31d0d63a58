#include "cli/security.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include <fmt/format.h>

#include "cli/make_credentials_sh.h"
#include "cli/script.h"
#include "common/checkpoint_file.h"
#include "common/error.h"
#include "common/log.h"

namespace skysep::cli {
namespace fs = std::filesystem;
namespace {

const char* ProtectionName(pb::Security s) {
  switch (s) {
    case pb::SIGN: return "sign";
    case pb::ENCRYPT: return "encrypt";
    case pb::AUTHENTICATE: return "none";
    case pb::OFF: break;
  }
  return "";
}

bool Complete(const std::string& dir) { return fs::exists(dir + "/complete"); }

// The protection the credentials in `dir` were made for (recorded beside them).
std::string ProtectionOf(const std::string& dir) {
  std::ifstream in(dir + "/protection");
  std::string p;
  in >> p;
  return p;
}

// Which make-credentials.sh made the credentials in `dir` (recorded beside them): a newer one
// may grant other topics.
std::string ScriptOf(const std::string& dir) {
  std::ifstream in(dir + "/script");
  std::string p;
  in >> p;
  return p;
}
std::string ThisScript() {
  const std::string_view sh(kMakeCredentialsSh);
  return fmt::format("{:016x}", Fnv1a64(sh.data(), sh.size()));
}

// Runs the embedded make-credentials.sh; throws with its output when it fails.
void MakeCredentials(const std::string& dir, int domain, const std::string& partition,
                     const std::string& protection) {
  const ScriptResult r =
      RunScript("bash", kMakeCredentialsSh, dir + ".make-credentials.sh",
                {dir, "--domain", std::to_string(domain), "--partition", partition, "--protection",
                 protection});
  if (r.status != 0) {
    throw Error(ErrorCode::kUnavailable,
                fmt::format("cannot create the run's DDS Security credentials in {} (openssl; "
                            "set transport.security=off to run without them):\n{}", dir, r.output));
  }
  std::ofstream(dir + "/protection") << protection << "\n";
  std::ofstream(dir + "/script") << ThisScript() << "\n";
}

// Holds an exclusive flock on `path` for its lifetime.
class FileLock {
 public:
  explicit FileLock(const std::string& path) : fd_(::open(path.c_str(), O_CREAT | O_RDWR, 0600)) {
    if (fd_ < 0) throw Error(ErrorCode::kIo, "cannot open lock file '" + path + "'");
    ::flock(fd_, LOCK_EX);
  }
  ~FileLock() {
    ::flock(fd_, LOCK_UN);
    ::close(fd_);
  }
  FileLock(const FileLock&) = delete;
  FileLock& operator=(const FileLock&) = delete;

 private:
  int fd_;
};

}  // namespace

std::optional<dds::Credentials> RunCredentials(const pb::Config& c, const std::string& run_id,
                                               const std::string& role) {
  const pb::TransportConfig& t = c.transport();
  if (t.security() == pb::OFF) {
    static bool warned = false;
    if (!warned) {
      warned = true;
      log::Get("dds")->warn("transport.security = off: any participant on DDS domain {} can join "
                            "this run, read its data and send it commands", t.domain_id());
    }
    return std::nullopt;
  }
  if (!t.security_dir().empty()) {
    if (!Complete(t.security_dir())) {
      throw Error(ErrorCode::kNotFound,
                  fmt::format("transport.security_dir = '{}': no complete credentials there "
                              "(make them with deploy/security/make-credentials.sh)",
                              t.security_dir()));
    }
    return dds::Credentials{t.security_dir(), role};
  }
  const std::string run_dir = fs::absolute(c.run().out_dir() + "/" + run_id).string();
  const std::string dir = run_dir + "/security";
  const std::string protection = ProtectionName(t.security());
  fs::create_directories(run_dir);
  FileLock lock(run_dir + "/.security.lock");
  if (Complete(dir) && ProtectionOf(dir) != protection) {
    log::Get("dds")->info("transport.security changed to {}: making new credentials in {}",
                          protection, dir);
    fs::remove_all(dir);
  } else if (Complete(dir) && ScriptOf(dir) != ThisScript()) {
    log::Get("dds")->info("the credentials in {} were made by another skysep (its topics' grants "
                          "may differ): making new ones", dir);
    fs::remove_all(dir);
  }
  if (!Complete(dir)) {
    MakeCredentials(dir, t.domain_id(), run_id, protection);
    log::Get("dds")->debug("made the run's DDS Security credentials in {}", dir);
  }
  return dds::Credentials{dir, role};
}

}  // namespace skysep::cli
