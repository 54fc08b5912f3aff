// CGAL peer (Debian libcgal-dev): Delaunay_triangulation_3 with exact predicates
// (Exact_predicates_inexact_constructions_kernel), then the volume of every bounded dual
// (Voronoi) cell: for each finite Delaunay edge (v, w) whose incident tetrahedra are all
// finite, the dual face is the polygon of their circumcentres and contributes the pyramid
// |vw| / 6 x area to both v and w. No walls and no periodicity (CGAL's unbounded diagram of the
// same points; hull cells are unbounded and skipped). Usage: cgal POINTS. One JSON line;
// elapsed excludes reading.
#include "points.h"
#include <CGAL/Delaunay_triangulation_3.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Triangulation_cell_base_with_info_3.h>
#include <CGAL/Triangulation_vertex_base_with_info_3.h>

typedef CGAL::Exact_predicates_inexact_constructions_kernel K;
typedef CGAL::Triangulation_vertex_base_with_info_3<unsigned, K> Vb;
typedef CGAL::Triangulation_cell_base_with_info_3<K::Point_3, K> Cb;
typedef CGAL::Triangulation_data_structure_3<Vb, Cb> Tds;
typedef CGAL::Delaunay_triangulation_3<K, Tds> DT;

int main(int argc, char** argv) {
    if (argc != 2) {
        std::fprintf(stderr, "usage: cgal POINTS\n");
        return 2;
    }
    Points p = read_points(argv[1]);
    size_t n = p.size();
    std::vector<std::pair<K::Point_3, unsigned>> pts;
    pts.reserve(n);
    for (size_t i = 0; i < n; i++) pts.push_back({K::Point_3(p.x[i], p.y[i], p.z[i]), (unsigned)i});
    auto t0 = std::chrono::steady_clock::now();
    DT dt(pts.begin(), pts.end());
    for (auto c = dt.finite_cells_begin(); c != dt.finite_cells_end(); ++c)
        c->info() = CGAL::circumcenter(c->vertex(0)->point(), c->vertex(1)->point(),
                                       c->vertex(2)->point(), c->vertex(3)->point());
    std::vector<double> vol(n, 0.0);
    std::vector<char> unbounded(n, 0);
    std::vector<K::Point_3> poly;
    for (auto e = dt.finite_edges_begin(); e != dt.finite_edges_end(); ++e) {
        auto v = e->first->vertex(e->second), w = e->first->vertex(e->third);
        auto c0 = dt.incident_cells(*e), c = c0;
        poly.clear();
        bool finite = true;
        do {
            if (dt.is_infinite(c)) {
                finite = false;
                break;
            }
            poly.push_back(c->info());
        } while (++c != c0);
        if (!finite) {
            unbounded[v->info()] = unbounded[w->info()] = 1;
            continue;
        }
        K::Vector_3 a(0, 0, 0);
        for (size_t k = 1; k + 1 < poly.size(); k++)
            a = a + CGAL::cross_product(poly[k] - poly[0], poly[k + 1] - poly[0]);
        double area = 0.5 * std::sqrt(a.squared_length());
        double h = std::sqrt(CGAL::squared_distance(v->point(), w->point()));
        vol[v->info()] += h * area / 6.0;
        vol[w->info()] += h * area / 6.0;
    }
    double el = seconds_since(t0);
    double total = 0;
    size_t bounded = 0;
    for (size_t i = 0; i < n; i++)
        if (!unbounded[i]) {
            total += vol[i];
            bounded++;
        }
    std::printf("{\"peer\":\"cgal\",\"cells\":%zu,\"bounded_cells\":%zu,\"elapsed_s\":%.6f,"
                "\"cells_per_s\":%.1f,\"bounded_volume\":%.15g,\"threads\":1}\n",
                n, bounded, el, n / el, total);
    return 0;
}
