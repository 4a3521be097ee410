// The one header a user includes: every policy, tissue model and the scene.
#pragma once

#include "sinew/collide/none.hpp"
#include "sinew/core/config.hpp"
#include "sinew/core/error.hpp"
#include "sinew/core/view.hpp"
#include "sinew/exec/openmp.hpp"
#include "sinew/exec/serial.hpp"
#include "sinew/integrate/explicit_euler.hpp"
#include "sinew/integrate/problems.hpp"
#include "sinew/integrate/rk4.hpp"
#include "sinew/integrate/semi_implicit_euler.hpp"
#include "sinew/integrate/velocity_verlet.hpp"
#include "sinew/model/leg.hpp"
#include "sinew/scene/scene.hpp"
#include "sinew/skeleton/skeleton.hpp"
#include "sinew/tissue/muscle_surface.hpp"
#include "sinew/tissue/spring_muscle.hpp"
