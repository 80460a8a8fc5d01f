// The swarm benchmark's circle flown by RVO2 (ORCA), for a side-by-side comparison.
//
// Built by wingfield.bench.rvo2 against the RVO2 sources of an installed copy of the
// library; not part of wingfield itself. The geometry is the swarm case's: N agents
// evenly on a circle of radius 8 N m, each to its antipode, at 15 m/s, dt = 0.1 s.
// RVO2's own Circle example, scaled by ten (agent spacing over radius is then the same,
// 3.35 there, 3.33 here): radius 15 m (two agents touch at b = 30 m), neighbour
// distance 150 m, at most 10 neighbours, time horizons 10 s, maximum speed 15 m/s.
// Every agent starts at its preferred velocity, as the UAVs do.
//
// Usage: rvo2_circle N STEPS FLIGHTS. Threads: OMP_NUM_THREADS. Prints one JSON object:
// the seconds of each flight's STEPS steps (each after one untimed step), the thread
// count, and from one more, untimed flight the pairs that came closer than 2 radii
// (at the ends of steps) and the closest distance over their radius sum.

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <set>
#include <utility>
#include <vector>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "RVO.h"

namespace {

const float kSpeed = 15.0f;
const float kRadius = 15.0f;
const float kNeighbourDistance = 150.0f;
const std::size_t kMaxNeighbours = 10;
const float kTimeHorizon = 10.0f;
const float kTimeStep = 0.1f;
const double kPi = 3.14159265358979323846;

struct Circle {
  RVO::RVOSimulator simulator;
  std::vector<RVO::Vector2> goals;
};

RVO::Vector2 toward(const RVO::Vector2 &from, const RVO::Vector2 &to) {
  RVO::Vector2 offset = to - from;
  float length = RVO::abs(offset);
  return length > 0.0f ? offset * (kSpeed / length) : RVO::Vector2(0.0f, 0.0f);
}

void build(Circle &circle, int agents) {
  circle.simulator.setTimeStep(kTimeStep);
  circle.simulator.setAgentDefaults(kNeighbourDistance, kMaxNeighbours, kTimeHorizon,
                                    kTimeHorizon, kRadius, kSpeed);
  double radius = 8.0 * agents;
  for (int index = 0; index < agents; ++index) {
    double angle = 2.0 * kPi * index / agents;
    RVO::Vector2 start(static_cast<float>(radius * std::cos(angle)),
                       static_cast<float>(radius * std::sin(angle)));
    std::size_t id = circle.simulator.addAgent(start);
    circle.goals.push_back(-start);
    circle.simulator.setAgentVelocity(id, toward(start, -start));
  }
}

void step(Circle &circle) {
  std::size_t count = circle.simulator.getNumAgents();
  for (std::size_t index = 0; index < count; ++index) {
    circle.simulator.setAgentPrefVelocity(
        index, toward(circle.simulator.getAgentPosition(index), circle.goals[index]));
  }
  circle.simulator.doStep();
}

}  // namespace

int main(int argc, char **argv) {
  if (argc != 4) {
    std::fprintf(stderr, "usage: %s N STEPS FLIGHTS\n", argv[0]);
    return 2;
  }
  int agents = std::atoi(argv[1]);
  int steps = std::atoi(argv[2]);
  int flights = std::atoi(argv[3]);
  if (agents < 2 || steps < 1 || flights < 1) {
    std::fprintf(stderr, "N must be at least 2, STEPS and FLIGHTS at least 1\n");
    return 2;
  }
  int threads = 1;
#ifdef _OPENMP
  threads = omp_get_max_threads();
#endif
  std::printf("{\"n_agents\": %d, \"steps\": %d, \"threads\": %d, \"seconds\": [", agents,
              steps, threads);
  for (int flight = 0; flight < flights; ++flight) {
    Circle circle;
    build(circle, agents);
    step(circle);
    auto start = std::chrono::steady_clock::now();
    for (int index = 0; index < steps; ++index) step(circle);
    std::chrono::duration<double> elapsed = std::chrono::steady_clock::now() - start;
    std::printf("%s%.9f", flight ? ", " : "", elapsed.count());
  }
  // separations, from each agent's neighbours (the closest ones are always among them)
  Circle circle;
  build(circle, agents);
  std::set<std::pair<std::size_t, std::size_t>> violated;
  double closest = INFINITY;
  for (int index = 0; index <= steps; ++index) {
    step(circle);
    for (std::size_t agent = 0; agent < circle.simulator.getNumAgents(); ++agent) {
      RVO::Vector2 here = circle.simulator.getAgentPosition(agent);
      std::size_t count = circle.simulator.getAgentNumAgentNeighbors(agent);
      for (std::size_t slot = 0; slot < count; ++slot) {
        std::size_t other = circle.simulator.getAgentAgentNeighbor(agent, slot);
        double distance = RVO::abs(here - circle.simulator.getAgentPosition(other));
        if (distance / (2.0 * kRadius) < closest) closest = distance / (2.0 * kRadius);
        if (distance < 2.0 * kRadius) {
          violated.insert(std::make_pair(agent < other ? agent : other,
                                         agent < other ? other : agent));
        }
      }
    }
  }
  std::printf("], \"violations\": %zu, \"closest_over_b\": %.6f}\n", violated.size(),
              closest);
  return 0;
}
