#pragma once
// Bounds on every number read from a URDF or an actuator sidecar, checked at load time
// (urdf_check.cpp, urdf_loader.cpp) and documented in robots/README.md ("Limits").

namespace motopt {

// URDF. Together the bounds keep every product in the dynamics far from overflow, e.g.
// m·L·q̇² ≤ 1e5 kg · 1e3 m · (1e4 rad/s)² = 1e16 N per link.
/// Bytes of a URDF file: 400× HRP-2's 20 kB (31 links), room for kMaxLinks richly described links;
/// bounds the XML parse (well under a second) before the link count is known.
inline constexpr long long kMaxUrdfBytes = 8 << 20;
/// Links (and joints) in one URDF: the model keeps nq×nq structure (Model::related) and the loader
/// recurses once per link; 30× HRP-2's size.
inline constexpr int kMaxLinks = 1000;
/// |x|, |y|, |z| of any <origin xyz> and geometry size, m: no robot is a kilometre long.
inline constexpr double kMaxLength = 1e3;
/// |roll|, |pitch|, |yaw| and |lower|, |upper| of a joint, rad: ~160 turns, past any multi-turn joint.
inline constexpr double kMaxAngle = 1e3;
/// <mass value>, kg: heavier than any robot (a 100 t machine).
inline constexpr double kMaxMass = 1e5;
/// |ixx| … |izz|, kg·m²: the heaviest mass at 30 m from its centre (kMaxMass · 30², rounded up).
inline constexpr double kMaxInertia = 1e8;
/// |component| of an <axis xyz> (it is normalized): keeps |a|² finite.
inline constexpr double kMaxAxisComponent = 1e3;
/// <limit effort>, N·m: ten times the largest industrial-robot joint torques.
inline constexpr double kMaxEffort = 1e6;
/// <limit velocity>, rad/s: ~95,000 rpm, above any motor shaft.
inline constexpr double kMaxVelocity = 1e4;
/// <dynamics damping> (N·m·s/rad) and <dynamics friction> (N·m): as the effort bound.
inline constexpr double kMaxFriction = 1e6;

// Actuator sidecar (robots/<name>.actuators.toml).
/// gear_ratio in (0, kMaxGearRatio]: multi-stage reductions stay below ~1e4.
inline constexpr double kMaxGearRatio = 1e5;
/// torque_constant in (0, kMaxTorqueConstant] N·m/A: the largest motors are ~10 N·m/A.
inline constexpr double kMaxTorqueConstant = 1e3;
/// winding_resistance in [0, kMaxWindingResistance] Ω: small motors are ~100 Ω.
inline constexpr double kMaxWindingResistance = 1e6;
// stall_torque in (0, kMaxEffort] N·m and no_load_speed in (0, kMaxVelocity] rad/s, as the URDF <limit>.

}  // namespace motopt
