#pragma once
// Which preconditioner the static path's GMRES uses (TangentSolverSettings, PathSettings).
namespace qg::statics {

// The CHOLMOD factor of the tangent's symmetric part, or one BoomerAMG V-cycle on it (cheaper to
// build and to apply, more GMRES iterations on weakly coordinated networks;
// docs/log/2026-12-17-amg.md). Auto: the factor unless CHOLMOD's symbolic analysis predicts more
// than TangentSolverSettings::amg_above_factor_nonzeros entries in it, then AMG (where hypre is
// built in): the factor's fill grows ~N^1.85 (4.4 GB at 32 000 grains), AMG's memory and cost
// ~N (docs/static-solver.md, "Which preconditioner").
enum class Preconditioner { Cholmod, Amg, Auto };

const char* to_string(Preconditioner p);  // "cholmod", "amg", "auto"

bool amg_available();  // built with hypre (amg.cpp)

}  // namespace qg::statics
