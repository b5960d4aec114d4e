#pragma once
// The state commands as library jobs, shared by the command-line tool and the Python module:
// `info` (describe a state). Reading and writing (`convert`) are read_state / write_state
// (quasigran/io/state_io.hpp). Options that only choose how the CLI presents a result (--json)
// stay in the CLI.
#include "quasigran/core/state.hpp"
#include "quasigran/study/hooks.hpp"

#include <nlohmann/json.hpp>

namespace qg::study {

struct InfoOptions {};  // `info` has no options besides --json

struct InfoResult {
  nlohmann::json summary;  // what `quasigran info --json` prints (qg::describe)
};

InfoResult run_info(const State& state, const InfoOptions& options = {}, const Hooks& hooks = {});

}  // namespace qg::study
