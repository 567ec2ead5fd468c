# Grasp quality metrics: penetration, solid intersection volume, simulation displacement
# (Bullet), contact and diversity. Bullet stays private to this module: no public header
# includes it.
find_package(Bullet REQUIRED)  # CMake's FindBullet: BULLET_INCLUDE_DIRS, BULLET_LIBRARIES
# Debian also ships Bullet built in double precision (suffix -float64), the precision pybullet
# is built with; prefer it and fall back to the single-precision libraries.
find_library(OAKINK_BULLET_DYNAMICS_F64 BulletDynamics-float64)
find_library(OAKINK_BULLET_COLLISION_F64 BulletCollision-float64)
find_library(OAKINK_BULLET_MATH_F64 LinearMath-float64)
mark_as_advanced(OAKINK_BULLET_DYNAMICS_F64 OAKINK_BULLET_COLLISION_F64 OAKINK_BULLET_MATH_F64)
if(OAKINK_BULLET_DYNAMICS_F64 AND OAKINK_BULLET_COLLISION_F64 AND OAKINK_BULLET_MATH_F64)
  set(OAKINK_BULLET_LIBS ${OAKINK_BULLET_DYNAMICS_F64} ${OAKINK_BULLET_COLLISION_F64}
      ${OAKINK_BULLET_MATH_F64})
  set(OAKINK_BULLET_DEFS BT_USE_DOUBLE_PRECISION)
else()
  set(OAKINK_BULLET_LIBS ${BULLET_LIBRARIES})
  set(OAKINK_BULLET_DEFS "")
endif()

oakink_add_module(metrics
  SOURCES
    close_holes.cpp
    penetration.cpp
    intersection.cpp
    convex_hull.cpp
    convex_decomposition.cpp
    simulation.cpp
    contact.cpp
    diversity.cpp
    evaluator.cpp
  DEPS oakink::geom
  PRIVATE_DEPS ${OAKINK_BULLET_LIBS} Threads::Threads)
target_include_directories(oakink_metrics SYSTEM PRIVATE ${BULLET_INCLUDE_DIRS})
target_compile_definitions(oakink_metrics PRIVATE ${OAKINK_BULLET_DEFS})
