// Shared by the peer drivers: reads the benchmark's point files ("x y z" per line, 17
// significant digits, so every driver sees the same f64 values) and prints one JSON line.
#pragma once
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <vector>

struct Points {
    std::vector<double> x, y, z;
    size_t size() const { return x.size(); }
};

inline Points read_points(const char* path) {
    Points p;
    FILE* f = std::fopen(path, "r");
    if (!f) {
        std::fprintf(stderr, "cannot open %s\n", path);
        std::exit(2);
    }
    double a, b, c;
    while (std::fscanf(f, "%lf %lf %lf", &a, &b, &c) == 3) {
        p.x.push_back(a);
        p.y.push_back(b);
        p.z.push_back(c);
    }
    std::fclose(f);
    return p;
}

inline double seconds_since(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}
