// What the evaluation commands (eval, sweep, tune-mvp, stress, frontier) share: --policy and
// the base config a checkpoint gives.
#pragma once

#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "evaluation/evaluation.h"

namespace skysep::cli {

// Throws Error(kInvalidArgument) for an empty list and what ParsePolicy throws.
std::vector<evaluation::PolicySpec> ParsePolicies(const std::vector<std::string>& names);
// The first checkpoint's config (the env it was trained on), or null.
const pb::Config* BaseConfig(const std::vector<evaluation::PolicySpec>& specs);
bool AnyTrained(const std::vector<evaluation::PolicySpec>& specs);
// --attention-k K for trained transformers and rel-gru (-1 keeps each checkpoint's).
void AddAttentionKOption(CLI::App* cmd, int64_t* k);
// --policy NAME[,NAME...] (repeatable).
void AddPolicyOption(CLI::App* cmd, std::vector<std::string>* policies);

}  // namespace skysep::cli
