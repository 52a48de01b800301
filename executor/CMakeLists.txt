# executor: see the commits that fill it in.
