"""The saturated loop u = sat(-K x): the generalized sector condition (Hu & Lin; Tarbouriech et al.)."""
