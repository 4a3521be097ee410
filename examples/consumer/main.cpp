// The smallest use of sinew from another project: one header, one scene, a few steps.
#include <cstdio>

#include <sinew/sinew.hpp>

int main() {
  auto leg = sinew::model::leg_skeleton<double>();
  sinew::SpringMuscle<double> muscles(sinew::model::knee_muscles<double>(leg));
  sinew::Scene<sinew::SemiImplicitEuler, sinew::NoCollision, sinew::Serial, sinew::SpringMuscle<double>> scene(leg, {},
                                                                                                               muscles);
  scene.tissue<0>().set_activation(0, 1.0);
  scene.advance(0.1);
  std::printf("consumer: knee at %.2f rad after %ld steps\n", scene.joint_angle(1), long(scene.step_count()));
  return scene.joint_angle(1) > 0 ? 0 : 1;
}
