// The state jobs (quasigran/study/state_jobs.hpp).
#include "quasigran/study/state_jobs.hpp"

#include "quasigran/analysis/packing.hpp"

namespace qg::study {

InfoResult run_info(const State& state, const InfoOptions& /*options*/, const Hooks& /*hooks*/) {
  return {qg::describe(state)};
}

}  // namespace qg::study
