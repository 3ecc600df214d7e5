//! System identification from time-domain data (in progress).
