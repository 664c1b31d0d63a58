// Checking that code refuses what it should, with the code and message a user would see.
// Header-only.
#pragma once

#include <exception>
#include <functional>
#include <string>

#include <gtest/gtest.h>

#include "common/error.h"

namespace skysep::testing {

// What `f` threw: a skysep::Error of code `expected` (its message returned); a failure of the
// test otherwise (no error, another code, or another exception).
inline std::string ErrorOf(const std::function<void()>& f, ErrorCode expected) {
  try {
    f();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), expected) << e.what();
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "not a skysep::Error: " << e.what();
    return e.what();
  }
  ADD_FAILURE() << "no error thrown";
  return "";
}

inline bool Has(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

}  // namespace skysep::testing
