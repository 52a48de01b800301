# DDS round-trip benchmark: see the commit that fills it in.
