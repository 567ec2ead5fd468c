#include "oakink/metrics/contact.hpp"

#include "oakink/metrics/penetration.hpp"

namespace oakink::metrics {

bool in_contact(const Eigen::VectorXd& signed_distances, double threshold_m) {
  for (Eigen::Index i = 0; i < signed_distances.size(); ++i)
    if (signed_distances[i] < threshold_m) return true;
  return false;
}

bool hand_in_contact(const geom::Mesh& hand, const geom::Mesh& object, double threshold_m) {
  return in_contact(ObjectProximity(object).signed_distances(hand.V, threshold_m), threshold_m);
}

double contact_ratio(const std::vector<bool>& contacts) {
  if (contacts.empty()) return 0;
  std::size_t n = 0;
  for (bool c : contacts) n += c;
  return double(n) / double(contacts.size());
}

}  // namespace oakink::metrics
