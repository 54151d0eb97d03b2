#pragma once
// Every lumped-vs-FE (and FE-vs-FE) error definition, as a function of the pose record. NaN
// where the error does not exist: a model not computed, a mode unpaired, a zero reference.
#include "compare/evaluate.hpp"

namespace stiffmap::compare {

// Relative difference (a - b) / |b|; NaN when b is 0 or either is not finite.
double relative(double a, double b);

// Lumped-minus-FE deflection errors, normalised by the FE deflection's size |(dx, dy, L dtheta)|
// (L = the platform half-length L5): a component that vanishes by symmetry would make a
// per-component ratio meaningless. dtheta is NaN without the passive chain.
struct DeflectionErrors {
  double dx, dy, dtheta, norm;
};
DeflectionErrors deflection_errors(const PoseRecord& p, Variant v, double L);

// The FE frequency paired with lumped mode i (0-based), Hz; NaN when unpaired or not computed.
double paired_frequency(const VariantResult& fe, int i);

// (lumped f_i - its paired FE frequency) / FE, i 0-based.
double frequency_error(const PoseRecord& p, Variant v, int i);

// (lumped f_1 - the lowest FE frequency) / FE, whatever mode that is.
double lowest_frequency_error(const PoseRecord& p, Variant v);

// |C_a - C_ref|_F / |C_ref|_F over the variant's block, rotations scaled by L so that every
// entry is m/N.
double compliance_difference(const VariantResult& a, const VariantResult& ref, Variant v, double L);

}  // namespace stiffmap::compare
