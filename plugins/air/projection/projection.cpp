// Plugin "projection": the air of the paper's section 2.2 (Eq 18, 19; model-notes
// section 3), volume-averaged Navier-Stokes (incompressible, or an isothermal gas) with implicit drag, solved by
// a projection method on a staggered grid (see projection_solver.hpp).

#include "projection_solver.hpp"

#include <grainflow/plugin.hpp>

GRAINFLOW_PLUGIN(grainflow::projection::ProjectionSolver, "projection", "1.2.0",
                 "Volume-averaged air on a staggered grid (Eq 18, 19; incompressible or isothermal): 4th-order convection, Heun RK2, "
                 "implicit drag, multigrid-preconditioned pressure",
                 grainflow::projection::kParameterSchema)
