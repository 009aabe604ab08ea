// ORCA velocity selection; see orca.h for the source (van den Berg et al. 2011).
#include "env/orca.h"

#include <algorithm>

#include "env/check.h"

namespace crowdrl::env {
namespace {

constexpr float kEpsilon = 0.00001f;

using Line = OrcaSolver::Line;

Vec2f Normalize(Vec2f v) { return v / std::sqrt(AbsSq(v)); }

// 1-D program on line `line_no`, clipped by the speed circle and the lines
// before it. Returns false when that segment is empty.
bool LinearProgram1(const std::vector<Line>& lines, size_t line_no,
                    float radius, Vec2f opt_velocity, bool direction_opt,
                    Vec2f& result) {
  const Line& line = lines[line_no];
  const float dot_product = Dot(line.point, line.direction);
  const float discriminant =
      dot_product * dot_product + radius * radius - AbsSq(line.point);
  if (discriminant < 0.0f) return false;  // the speed circle misses the line
  const float sqrt_discriminant = std::sqrt(discriminant);
  float t_left = -dot_product - sqrt_discriminant;
  float t_right = -dot_product + sqrt_discriminant;

  for (size_t i = 0; i < line_no; ++i) {
    const float denominator = Det(line.direction, lines[i].direction);
    const float numerator = Det(lines[i].direction, line.point - lines[i].point);
    if (std::fabs(denominator) <= kEpsilon) {
      // Parallel lines: either all of this line is permitted or none of it.
      if (numerator < 0.0f) return false;
      continue;
    }
    const float t = numerator / denominator;
    if (denominator >= 0.0f) {
      t_right = std::min(t_right, t);
    } else {
      t_left = std::max(t_left, t);
    }
    if (t_left > t_right) return false;
  }

  if (direction_opt) {
    // Optimise a direction: take the far end along it.
    result = Dot(opt_velocity, line.direction) > 0.0f
                 ? line.point + t_right * line.direction
                 : line.point + t_left * line.direction;
  } else {
    // Optimise closest point to opt_velocity, clamped to the segment.
    const float t = Dot(line.direction, opt_velocity - line.point);
    if (t < t_left) {
      result = line.point + t_left * line.direction;
    } else if (t > t_right) {
      result = line.point + t_right * line.direction;
    } else {
      result = line.point + t * line.direction;
    }
  }
  return true;
}

// Incremental 2-D program. Returns lines.size() on success, else the index of
// the first line that could not be satisfied (result then holds the optimum
// of the lines before it).
size_t LinearProgram2(const std::vector<Line>& lines, float radius,
                      Vec2f opt_velocity, bool direction_opt, Vec2f& result) {
  if (direction_opt) {
    result = radius * opt_velocity;  // opt_velocity is a unit vector here
  } else if (AbsSq(opt_velocity) > radius * radius) {
    result = radius * Normalize(opt_velocity);
  } else {
    result = opt_velocity;
  }
  for (size_t i = 0; i < lines.size(); ++i) {
    if (Det(lines[i].direction, lines[i].point - result) > 0.0f) {
      // The current optimum violates line i: re-optimise on that line.
      const Vec2f previous = result;
      if (!LinearProgram1(lines, i, radius, opt_velocity, direction_opt,
                          result)) {
        result = previous;
        return i;
      }
    }
  }
  return lines.size();
}

// Infeasible case: minimise the largest violation over lines begin_line..,
// a 3-D program solved as a sequence of 2-D ones on projected lines.
void LinearProgram3(const std::vector<Line>& lines, size_t begin_line,
                    float radius, std::vector<Line>& projected,
                    Vec2f& result) {
  float distance = 0.0f;
  for (size_t i = begin_line; i < lines.size(); ++i) {
    if (Det(lines[i].direction, lines[i].point - result) <= distance) continue;
    projected.clear();
    for (size_t j = 0; j < i; ++j) {
      Line line;
      const float determinant = Det(lines[i].direction, lines[j].direction);
      if (std::fabs(determinant) <= kEpsilon) {
        if (Dot(lines[i].direction, lines[j].direction) > 0.0f) {
          continue;  // same direction: line j adds nothing
        }
        line.point = 0.5f * (lines[i].point + lines[j].point);
      } else {
        line.point = lines[i].point +
                     (Det(lines[j].direction, lines[i].point - lines[j].point) /
                      determinant) *
                         lines[i].direction;
      }
      line.direction = Normalize(lines[j].direction - lines[i].direction);
      projected.push_back(line);
    }
    const Vec2f previous = result;
    const Vec2f perpendicular{-lines[i].direction.y, lines[i].direction.x};
    if (LinearProgram2(projected, radius, perpendicular, true, result) <
        projected.size()) {
      // Only float rounding can make this fail; keep the previous answer.
      result = previous;
    }
    distance = Det(lines[i].direction, lines[i].point - result);
  }
}

}  // namespace

Vec2f OrcaSolver::ComputeVelocity(const OrcaQuery& q,
                                  const OrcaNeighbor* others, int num_others) {
  CROWDRL_DCHECK(q.max_speed > 0.0f, "ORCA max_speed must be > 0");
  CROWDRL_DCHECK(q.time_horizon > 0.0f, "ORCA time horizon must be > 0");
  CROWDRL_DCHECK(q.time_step > 0.0f, "ORCA time step must be > 0");

  // Neighbours within range, nearest first; ties keep input order.
  const float range_sq = q.neighbor_dist * q.neighbor_dist;
  neighbors_.clear();
  for (int i = 0; i < num_others; ++i) {
    const float dist_sq = AbsSq(q.position - others[i].position);
    if (!(dist_sq < range_sq)) continue;
    neighbors_.emplace_back(dist_sq, i);
    for (size_t k = neighbors_.size() - 1;
         k > 0 && neighbors_[k].first < neighbors_[k - 1].first; --k) {
      std::swap(neighbors_[k], neighbors_[k - 1]);
    }
  }

  lines_.clear();
  const float inv_time_horizon = 1.0f / q.time_horizon;
  for (const auto& [unused_dist_sq, index] : neighbors_) {
    const OrcaNeighbor& other = others[index];
    const Vec2f relative_position = other.position - q.position;
    const Vec2f relative_velocity = q.velocity - other.velocity;
    const float dist_sq = AbsSq(relative_position);
    const float combined_radius = q.radius + other.radius;
    const float combined_radius_sq = combined_radius * combined_radius;

    Line line;
    Vec2f u;
    if (dist_sq > combined_radius_sq) {
      // No collision: project w onto the truncated velocity-obstacle cone.
      const Vec2f w = relative_velocity - inv_time_horizon * relative_position;
      const float w_length_sq = AbsSq(w);
      const float dot_product1 = Dot(w, relative_position);
      if (dot_product1 < 0.0f &&
          dot_product1 * dot_product1 > combined_radius_sq * w_length_sq) {
        // Closest to the cut-off circle.
        const float w_length = std::sqrt(w_length_sq);
        const Vec2f unit_w = w / w_length;
        line.direction = {unit_w.y, -unit_w.x};
        u = (combined_radius * inv_time_horizon - w_length) * unit_w;
      } else {
        // Closest to one of the legs.
        const float leg = std::sqrt(dist_sq - combined_radius_sq);
        if (Det(relative_position, w) > 0.0f) {
          line.direction =
              Vec2f{relative_position.x * leg -
                        relative_position.y * combined_radius,
                    relative_position.x * combined_radius +
                        relative_position.y * leg} /
              dist_sq;
        } else {
          line.direction =
              -(Vec2f{relative_position.x * leg +
                          relative_position.y * combined_radius,
                      -relative_position.x * combined_radius +
                          relative_position.y * leg} /
                dist_sq);
        }
        const float dot_product2 = Dot(relative_velocity, line.direction);
        u = dot_product2 * line.direction - relative_velocity;
      }
    } else {
      // Already overlapping: resolve within one time step.
      const float inv_time_step = 1.0f / q.time_step;
      const Vec2f w = relative_velocity - inv_time_step * relative_position;
      const float w_length = std::sqrt(AbsSq(w));
      const Vec2f unit_w = w / w_length;
      line.direction = {unit_w.y, -unit_w.x};
      u = (combined_radius * inv_time_step - w_length) * unit_w;
    }
    // Reciprocity: the ego takes half of the change.
    line.point = q.velocity + 0.5f * u;
    lines_.push_back(line);
  }

  Vec2f result;
  const size_t failed =
      LinearProgram2(lines_, q.max_speed, q.pref_velocity, false, result);
  if (failed < lines_.size()) {
    LinearProgram3(lines_, failed, q.max_speed, projected_, result);
  }
  return result;
}

}  // namespace crowdrl::env
