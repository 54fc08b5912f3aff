// voro++ (Debian voro++-dev 0.4.6) peer: container fill, then every cell's volume, vertices,
// face areas, neighbours and face vertex lists. Usage: voro POINTS walled|periodic
// Unit box [0,1]^3 (walled) or [0,1)^3 (periodic). Prints one JSON line; elapsed excludes reading.
#include "points.h"
#include <cmath>
#include <cstring>
#include <voro++/voro++.hh>

int main(int argc, char** argv) {
    if (argc != 3) {
        std::fprintf(stderr, "usage: voro POINTS walled|periodic\n");
        return 2;
    }
    bool per = std::strcmp(argv[2], "periodic") == 0;
    Points p = read_points(argv[1]);
    size_t n = p.size();
    auto t0 = std::chrono::steady_clock::now();
    // voro++'s own block heuristic (pre_container::guess_optimal: 5.6 particles per block)
    int nb = std::max(1, (int)std::lround(std::cbrt(n / 5.6)));
    voro::container con(0, 1, 0, 1, 0, 1, nb, nb, nb, per, per, per, 8);
    for (size_t i = 0; i < n; i++) con.put((int)i, p.x[i], p.y[i], p.z[i]);
    voro::c_loop_all vl(con);
    voro::voronoicell_neighbor c;
    std::vector<int> neigh, fv;
    std::vector<double> areas, verts;
    double vol = 0;
    size_t faces = 0, cells = 0, fverts = 0;
    if (vl.start()) do {
            if (con.compute_cell(c, vl)) {
                double px, py, pz;
                vl.pos(px, py, pz);
                vol += c.volume();
                c.vertices(px, py, pz, verts);
                c.face_areas(areas);
                c.neighbors(neigh);
                c.face_vertices(fv);
                faces += neigh.size();
                fverts += fv.size();
                cells++;
            }
        } while (vl.inc());
    double el = seconds_since(t0);
    std::printf("{\"peer\":\"voro++\",\"cells\":%zu,\"elapsed_s\":%.6f,\"cells_per_s\":%.1f,"
                "\"total_volume\":%.15g,\"mean_faces\":%.6f,\"threads\":1}\n",
                cells, el, cells / el, vol, (double)faces / cells);
    return 0;
}
