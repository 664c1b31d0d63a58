#include "learner/bus_store.h"

#include <algorithm>
#include <random>
#include <stdexcept>

#include <fmt/format.h>

namespace skysep::learner {
namespace {

using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

constexpr auto kResendEvery = 1s;
constexpr auto kPollEvery = 20ms;

const char* OpName(pb::StoreRequest::Op op) {
  switch (op) {
    case pb::StoreRequest::SET:
      return "set";
    case pb::StoreRequest::GET:
      return "get";
    case pb::StoreRequest::ADD:
      return "add";
    case pb::StoreRequest::CHECK:
      return "check";
    case pb::StoreRequest::DELETE_KEY:
      return "delete";
    case pb::StoreRequest::NUM_KEYS:
      return "num_keys";
    case pb::StoreRequest::COMPARE_SET:
      return "compare_set";
    default:
      return "unknown";
  }
}

// c10d's kNoTimeout (0) waits for ever.
Clock::time_point DeadlineAfter(std::chrono::milliseconds timeout) {
  return timeout == c10d::Store::kNoTimeout ? Clock::time_point::max() : Clock::now() + timeout;
}

std::vector<uint8_t> Bytes(const std::string& s) { return {s.begin(), s.end()}; }
std::string String(const std::vector<uint8_t>& v) { return {v.begin(), v.end()}; }

pb::StoreRequest Request(pb::StoreRequest::Op op, const std::vector<std::string>& keys) {
  pb::StoreRequest r;
  r.set_op(op);
  for (const auto& k : keys) r.add_keys(k);
  return r;
}

std::string KeyList(const pb::StoreRequest& r) {
  std::string s;
  for (const auto& k : r.keys()) s += (s.empty() ? "'" : ", '") + k + "'";
  return s;
}

}  // namespace

BusStore::BusStore(int rank, int size, BusStoreTopics topics, std::chrono::milliseconds timeout)
    : c10d::Store(timeout),
      rank_(rank),
      size_(size),
      topics_(topics),
      incarnation_(std::random_device{}() | (uint64_t{std::random_device{}()} << 32) | 1) {
  if (rank_ == 0) {
    server_ = std::thread([this] { Serve(); });
  }
}

BusStore::~BusStore() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    stopping_ = true;
  }
  if (server_.joinable()) server_.join();
}

BusStore::Answer BusStore::Apply(const pb::StoreRequest& r) {
  Answer a;
  const std::string& key = r.keys_size() > 0 ? r.keys(0) : std::string();
  switch (r.op()) {
    case pb::StoreRequest::SET:
      keys_[key] = Bytes(r.value());
      a.ok = true;
      changed_.notify_all();
      break;
    case pb::StoreRequest::GET: {
      auto it = keys_.find(key);
      if (it != keys_.end()) {
        a.ok = true;
        a.value = it->second;
      }
      break;
    }
    case pb::StoreRequest::ADD: {
      auto& v = keys_[key];
      int64_t n = 0;
      if (!v.empty()) {
        try {
          n = std::stoll(String(v));
        } catch (const std::exception&) {
          n = 0;  // not a number: starts again from 0, as a counter
        }
      }
      n += r.delta();
      v = Bytes(std::to_string(n));
      a.ok = true;
      a.number = n;
      changed_.notify_all();
      break;
    }
    case pb::StoreRequest::CHECK:
      a.ok = std::all_of(r.keys().begin(), r.keys().end(),
                         [&](const std::string& k) { return keys_.count(k) > 0; });
      break;
    case pb::StoreRequest::DELETE_KEY:
      a.ok = keys_.erase(key) > 0;
      changed_.notify_all();
      break;
    case pb::StoreRequest::NUM_KEYS:
      a.ok = true;
      a.number = static_cast<int64_t>(keys_.size());
      break;
    case pb::StoreRequest::COMPARE_SET: {
      auto it = keys_.find(key);
      const std::vector<uint8_t> expected = Bytes(r.expected());
      if (it == keys_.end()) {
        if (expected.empty()) {
          keys_[key] = Bytes(r.value());
          a.value = Bytes(r.value());
          a.ok = true;
          changed_.notify_all();
        } else {
          a.value = expected;  // c10d's convention: a missing key answers the expected value
        }
      } else if (it->second == expected) {
        it->second = Bytes(r.value());
        a.value = it->second;
        a.ok = true;
        changed_.notify_all();
      } else {
        a.value = it->second;
      }
      break;
    }
    default:
      break;
  }
  return a;
}

void BusStore::Serve() {
  while (true) {
    {
      std::lock_guard<std::mutex> lock(mu_);
      if (stopping_) return;
    }
    for (auto& got : topics_.requests_in->Take(100ms)) {
      const pb::StoreRequest& r = got.message;
      pb::StoreReply reply;
      {
        std::lock_guard<std::mutex> lock(mu_);
        Last& last = last_[r.rank()];
        if (last.incarnation == r.incarnation() && r.id() <= last.id) {
          if (r.id() < last.id) continue;  // older than what was answered: the rank moved on
          reply = last.reply;              // a resend: the same answer, applied once
        } else {
          const Answer a = Apply(r);
          reply.set_rank(r.rank());
          reply.set_incarnation(r.incarnation());
          reply.set_id(r.id());
          reply.set_ok(a.ok);
          reply.set_value(String(a.value));
          reply.set_number(a.number);
          last = {r.incarnation(), r.id(), reply};
          ++served_;
        }
      }
      try {
        topics_.replies_out->Publish(reply);
      } catch (const std::exception&) {
        // The bus refused it (a reader full for 60 s): the rank resends and gets it again.
      }
    }
  }
}

BusStore::Answer BusStore::Call(pb::StoreRequest r, std::chrono::milliseconds timeout) {
  if (rank_ == 0) {
    std::lock_guard<std::mutex> lock(mu_);
    return Apply(r);
  }
  std::lock_guard<std::mutex> lock(call_mu_);
  r.set_rank(static_cast<uint32_t>(rank_));
  r.set_incarnation(incarnation_);
  r.set_id(++next_id_);
  const auto deadline = DeadlineAfter(timeout);
  auto next_send = Clock::now();
  while (true) {
    if (Clock::now() >= next_send) {
      topics_.requests_out->Publish(r);
      next_send = Clock::now() + kResendEvery;
    }
    for (auto& got : topics_.replies_in->Take(kPollEvery)) {
      const pb::StoreReply& m = got.message;
      if (m.rank() == r.rank() && m.incarnation() == incarnation_ && m.id() == r.id()) {
        return {m.ok(), Bytes(m.value()), m.number()};
      }
    }
    if (Clock::now() >= deadline) {
      throw std::runtime_error(fmt::format(
          "learner rank {}/{}: rank 0's store did not answer a {} of {} within {} ms (is rank 0 "
          "running on this run and domain?)",
          rank_, size_, OpName(r.op()), KeyList(r).empty() ? "no key" : KeyList(r),
          timeout.count()));
    }
  }
}

void BusStore::set(const std::string& key, const std::vector<uint8_t>& value) {
  pb::StoreRequest r = Request(pb::StoreRequest::SET, {key});
  r.set_value(String(value));
  Call(r, timeout_);
}

std::vector<uint8_t> BusStore::compareSet(const std::string& key,
                                          const std::vector<uint8_t>& expected,
                                          const std::vector<uint8_t>& desired) {
  pb::StoreRequest r = Request(pb::StoreRequest::COMPARE_SET, {key});
  r.set_expected(String(expected));
  r.set_value(String(desired));
  return Call(r, timeout_).value;
}

std::vector<uint8_t> BusStore::get(const std::string& key) {
  wait({key});
  return Call(Request(pb::StoreRequest::GET, {key}), timeout_).value;
}

int64_t BusStore::add(const std::string& key, int64_t value) {
  pb::StoreRequest r = Request(pb::StoreRequest::ADD, {key});
  r.set_delta(value);
  return Call(r, timeout_).number;
}

bool BusStore::deleteKey(const std::string& key) {
  return Call(Request(pb::StoreRequest::DELETE_KEY, {key}), timeout_).ok;
}

bool BusStore::check(const std::vector<std::string>& keys) {
  return Call(Request(pb::StoreRequest::CHECK, keys), timeout_).ok;
}

int64_t BusStore::getNumKeys() {
  return Call(Request(pb::StoreRequest::NUM_KEYS, {}), timeout_).number;
}

void BusStore::wait(const std::vector<std::string>& keys) { wait(keys, timeout_); }

void BusStore::wait(const std::vector<std::string>& keys,
                    const std::chrono::milliseconds& timeout) {
  const auto deadline = DeadlineAfter(timeout);
  const auto all_there = [&] {
    return std::all_of(keys.begin(), keys.end(),
                       [&](const std::string& k) { return keys_.count(k) > 0; });
  };
  if (rank_ == 0) {
    std::unique_lock<std::mutex> lock(mu_);
    if (changed_.wait_until(lock, deadline, all_there)) return;
  } else {
    while (Clock::now() < deadline) {
      const auto left =
          deadline == Clock::time_point::max()
              ? c10d::Store::kNoTimeout
              : std::max(
                    std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now()),
                    std::chrono::milliseconds(1));
      if (Call(Request(pb::StoreRequest::CHECK, keys), left).ok) {
        return;
      }
      std::this_thread::sleep_for(kPollEvery);
    }
  }
  throw std::runtime_error(fmt::format("learner rank {}/{}: keys {} not set within {} ms", rank_,
                                       size_, KeyList(Request(pb::StoreRequest::CHECK, keys)),
                                       timeout.count()));
}

int64_t BusStore::served() const {
  std::lock_guard<std::mutex> lock(mu_);
  return served_;
}

}  // namespace skysep::learner
