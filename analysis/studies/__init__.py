"""The studies that judge the operators: claims, standard cases, symbols, maps."""
