#include "runtime/credentials.h"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <vector>

#include <fmt/format.h>

#include "runtime/make_credentials_sh.h"
#include "common/config.h"
#include "common/script.h"
#include "common/checkpoint_file.h"
#include "common/error.h"
#include "common/log.h"

namespace skysep::runtime {
namespace fs = std::filesystem;
namespace {

const char* ProtectionName(pb::Security s) {
  switch (s) {
    case pb::SIGN:
      return "sign";
    case pb::ENCRYPT:
      return "encrypt";
    case pb::AUTHENTICATE:
      return "none";
    case pb::OFF:
      break;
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
// The script and how it is called: credentials granting one domain (made before auto domains)
// count as another skysep's and are made again.
std::string ThisScript() {
  const std::string made = std::string(kMakeCredentialsSh) + "\n# --domain any";
  return fmt::format("{:016x}", Fnv1a64(made.data(), made.size()));
}

// Runs the embedded make-credentials.sh; throws with its output when it fails.
void MakeCredentials(const std::string& dir, const std::string& domain,
                     const std::string& partition, const std::string& protection) {
  const ScriptResult r =
      RunScript("bash", kMakeCredentialsSh, dir + ".make-credentials.sh",
                {dir, "--domain", domain, "--partition", partition, "--protection", protection});
  if (r.status != 0) {
    throw Error(ErrorCode::kUnavailable,
                fmt::format("cannot create the run's DDS Security credentials in {} (openssl; "
                            "set transport.security=off to run without them):\n{}",
                            dir, r.output));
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

// Credentials a run makes for itself are this user's alone: a directory another user made or
// can write (a world-writable out_dir) may hold a planted CA, and is refused.
void CheckOwnCredentials(const std::string& dir) {
  struct stat st {};
  if (::lstat(dir.c_str(), &st) != 0) return;  // not there yet: made below, by this user
  const auto refuse = [&](const std::string& what, const std::string& why) {
    throw Error(ErrorCode::kUnavailable,
                fmt::format("DDS Security: '{}' {}: credentials there could have been planted by "
                            "someone else; remove it (rm -r '{}') so the run makes its own, or put "
                            "the run in a directory only you can write (run.out_dir)",
                            what, why, dir));
  };
  if (!S_ISDIR(st.st_mode)) refuse(dir, "is not a directory");
  if (st.st_uid != ::geteuid())
    refuse(dir, fmt::format("belongs to uid {}, not to this user ({})", st.st_uid, ::geteuid()));
  if ((st.st_mode & 022) != 0) refuse(dir, "can be written by other users");
  for (const auto& entry : fs::directory_iterator(dir)) {
    struct stat fst {};
    const std::string f = entry.path().string();
    if (::lstat(f.c_str(), &fst) != 0) continue;
    if (fst.st_uid != ::geteuid())
      refuse(f, fmt::format("belongs to uid {}, not to this user", fst.st_uid));
    if ((fst.st_mode & 022) != 0 || S_ISLNK(fst.st_mode))
      refuse(f, "can be changed by other users (or is a link)");
  }
}

// A lab's CA is the lab's business; what makes it weak is said once.
void WarnAboutLabCredentials(const std::string& dir) {
  static bool warned = false;
  if (warned) return;
  std::vector<std::string> weak;
  for (const auto& entry : fs::directory_iterator(dir)) {
    const std::string name = entry.path().filename().string();
    if (name == "ca.key")
      weak.push_back(
          "ca.key lies beside the identities (whoever reads it can make any role's identity)");
    struct stat st {};
    if (name.size() > 4 && name.substr(name.size() - 4) == ".key" &&
        ::stat(entry.path().c_str(), &st) == 0 && (st.st_mode & 077) != 0) {
      weak.push_back(name + " can be read by other users");
    }
  }
  if (weak.empty()) return;
  warned = true;
  std::string list;
  for (const auto& w : weak) list += (list.empty() ? "" : "; ") + w;
  log::Get("dds")->warn(
      "transport.security_dir = '{}': {} (chmod 600 the keys; keep ca.key "
      "elsewhere)",
      dir, list);
}

}  // namespace

std::optional<dds::Credentials> RunCredentials(const pb::Config& c, const std::string& run_id,
                                               const std::string& role) {
  const pb::TransportConfig& t = c.transport();
  if (t.security() == pb::OFF) {
    static bool warned = false;
    if (!warned) {
      warned = true;
      log::Get("dds")->warn(
          "transport.security = off: any participant on DDS domain {} can join "
          "this run, read its data and send it commands",
          DomainId(t, run_id));
    }
    return std::nullopt;
  }
  if (t.security() == pb::AUTHENTICATE) {
    static bool warned = false;
    if (!warned) {
      warned = true;
      log::Get("dds")->warn(
          "transport.security = authenticate: messages are not signed; a host "
          "that copies a participant's identifiers from discovery can send as "
          "any role of this run (docs/security.md); use sign unless every host "
          "on the network is trusted");
    }
  }
  if (!t.security_dir().empty()) {
    if (!Complete(t.security_dir())) {
      throw Error(ErrorCode::kNotFound,
                  fmt::format("transport.security_dir = '{}': no complete credentials there "
                              "(make them with deploy/security/make-credentials.sh)",
                              t.security_dir()));
    }
    WarnAboutLabCredentials(t.security_dir());
    return dds::Credentials{t.security_dir(), role};
  }
  const std::string run_dir = fs::absolute(c.run().out_dir() + "/" + run_id).string();
  const std::string dir = run_dir + "/security";
  const std::string protection = ProtectionName(t.security());
  fs::create_directories(run_dir);
  FileLock lock(run_dir + "/.security.lock");
  CheckOwnCredentials(dir);
  // A monitor watches a run as it is: it never replaces the run's credentials (that would cut
  // the live run's processes off each other); it only makes them when there are none yet.
  if (role == "monitor" && Complete(dir)) {
    if (ProtectionOf(dir) != protection) {
      log::Get("dds")->info(
          "the run's credentials in {} are for transport.security = {}; the "
          "monitor uses them as they are",
          dir, ProtectionOf(dir));
    }
    return dds::Credentials{dir, role};
  }
  if (Complete(dir) && ProtectionOf(dir) != protection) {
    log::Get("dds")->info("transport.security changed to {}: making new credentials in {}",
                          protection, dir);
    fs::remove_all(dir);
  } else if (Complete(dir) && ScriptOf(dir) != ThisScript()) {
    log::Get("dds")->info(
        "the credentials in {} were made by another skysep (its topics' grants "
        "may differ): making new ones",
        dir);
    fs::remove_all(dir);
  }
  if (!Complete(dir)) {
    // Any domain: the run's own CA and partition already confine them to this run, and its
    // auto domain may change between sessions (FirstFreeDomain).
    MakeCredentials(dir, "any", run_id, protection);
    log::Get("dds")->debug("made the run's DDS Security credentials in {}", dir);
  }
  return dds::Credentials{dir, role};
}

}  // namespace skysep::runtime
