#pragma once
// Private to robot/*.cc: the MuJoCo side of ArmModel. Never include from a public header.
#include <mujoco/mujoco.h>

#include <vector>

namespace pulsevs::robot {

struct ArmModelMujoco {
  mjModel* model = nullptr;  // owned; immutable once ArmModel::Load returns
  int flange_site = -1;
  std::vector<int> qpos_adr, dof_adr, body;  // per DH joint
  // Per joint: subtree mass of link i and its joint anchor/axis are read from mjData; this is
  // the body whose subtree centre of mass gives the joint's gravity load.
  ~ArmModelMujoco() {
    if (model != nullptr) mj_deleteModel(model);
  }
};

}  // namespace pulsevs::robot
