// voro++ (Debian voro++-dev 0.4.6) cell dump for the face-by-face agreement check
// (benches/peers/voro_agree.sh): one line per cell, "id volume n j1 a1 j2 a2 ...", the
// neighbours (walls -1..-6 as in voronet: -(1 + 2 axis + high)) and face areas, all printed
// with 17 significant digits. Usage: voro_cells POINTS walled|periodic > CELLS
// Unit box [0,1]^3 (walled) or [0,1)^3 (periodic), the same container as voro.cc.
#include "points.h"
#include <cmath>
#include <cstring>
#include <voro++/voro++.hh>

int main(int argc, char** argv) {
    if (argc != 3) {
        std::fprintf(stderr, "usage: voro_cells POINTS walled|periodic\n");
        return 2;
    }
    bool per = std::strcmp(argv[2], "periodic") == 0;
    Points p = read_points(argv[1]);
    size_t n = p.size();
    int nb = std::max(1, (int)std::lround(std::cbrt(n / 5.6)));
    voro::container con(0, 1, 0, 1, 0, 1, nb, nb, nb, per, per, per, 8);
    for (size_t i = 0; i < n; i++) con.put((int)i, p.x[i], p.y[i], p.z[i]);
    voro::c_loop_all vl(con);
    voro::voronoicell_neighbor c;
    std::vector<int> neigh;
    std::vector<double> areas;
    size_t missing = 0;
    std::vector<char> seen(n, 0);
    if (vl.start()) do {
            int id = vl.pid();
            if (!con.compute_cell(c, vl)) continue;
            seen[id] = 1;
            c.neighbors(neigh);
            c.face_areas(areas);
            std::printf("%d %.17g %zu", id, c.volume(), neigh.size());
            for (size_t k = 0; k < neigh.size(); k++) std::printf(" %d %.17g", neigh[k], areas[k]);
            std::printf("\n");
        } while (vl.inc());
    for (size_t i = 0; i < n; i++) missing += !seen[i];
    if (missing) std::fprintf(stderr, "voro_cells: %zu cells not computed\n", missing);
    return 0;
}
