//! The frequency response near DC from a hold experiment (in progress).
