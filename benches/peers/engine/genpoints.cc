// Writes N uniform (Poisson) points in [0,1)^3, one "x y z" line each with 17 significant
// digits (exact round trip). Usage: genpoints N SEED > FILE
#include <cstdio>
#include <cstdlib>
#include <random>

int main(int argc, char** argv) {
    if (argc != 3) {
        std::fprintf(stderr, "usage: genpoints N SEED\n");
        return 2;
    }
    unsigned long long n = std::strtoull(argv[1], nullptr, 10);
    std::mt19937_64 rng(std::strtoull(argv[2], nullptr, 10));
    // 53 random bits / 2^53: uniform on [0, 1), exactly representable
    auto u = [&] { return (double)(rng() >> 11) * 0x1p-53; };
    for (unsigned long long i = 0; i < n; i++) {
        double x = u(), y = u(), z = u();
        std::printf("%.17g %.17g %.17g\n", x, y, z);
    }
    return 0;
}
