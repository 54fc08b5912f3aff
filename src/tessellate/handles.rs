//! Typed handles over a [`Tessellation`]: [`CellId`] and [`FaceId`] instead of raw indices, and
//! views that borrow the tessellation ([`CellView`], [`FaceView`]) so a caller walks cells,
//! their faces and their neighbours without index arithmetic.

use super::{CellRecord, Face, FaceRef, Neighbor, Polygon, Tessellation};

/// A cell of a tessellation: the index of its seed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, serde::Serialize)]
pub struct CellId(pub u32);

/// A face of a tessellation (each face stored once, shared by its two cells).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, serde::Serialize)]
pub struct FaceId(pub u32);

/// A cell and the tessellation it belongs to.
#[derive(Debug, Clone, Copy)]
pub struct CellView<'t> {
    t: &'t Tessellation,
    id: CellId,
}

/// A face seen from one of its cells (the polygon is oriented for that cell).
#[derive(Debug, Clone, Copy)]
pub struct FaceView<'t> {
    t: &'t Tessellation,
    id: FaceId,
    /// True when seen from the neighbour, not from the owner.
    reversed: bool,
}

impl Tessellation {
    /// The cell of seed `id`, if there is one.
    ///
    /// ```
    /// use voronet::{CellId, Domain, Options, Tessellation};
    /// let d = Domain::cube(1.0, false)?;
    /// let seeds = [[0.25, 0.5, 0.5], [0.75, 0.5, 0.5]];
    /// let t = Tessellation::new(&d, &seeds, &Options::default())?;
    /// let c = t.cell(CellId(0)).unwrap();
    /// // Two seeds split the unit cube at x = 0.5: a box of volume 1/2 with 6 faces, one of
    /// // them shared with cell 1.
    /// assert!((c.record().volume - 0.5).abs() < 1e-15);
    /// assert_eq!(c.faces().count(), 6);
    /// assert_eq!(c.neighbours().collect::<Vec<_>>(), vec![CellId(1)]);
    /// assert!(t.cell(CellId(2)).is_none());
    /// # Ok::<(), voronet::Error>(())
    /// ```
    pub fn cell(&self, id: CellId) -> Option<CellView<'_>> {
        ((id.0 as usize) < self.cells.len()).then_some(CellView { t: self, id })
    }

    /// Every cell, in seed order.
    pub fn iter_cells(&self) -> impl ExactSizeIterator<Item = CellView<'_>> + '_ {
        (0..self.cells.len() as u32).map(move |i| CellView {
            t: self,
            id: CellId(i),
        })
    }

    /// The face `id` seen from its owner, if there is one.
    pub fn face(&self, id: FaceId) -> Option<FaceView<'_>> {
        ((id.0 as usize) < self.faces.len()).then_some(FaceView {
            t: self,
            id,
            reversed: false,
        })
    }

    /// Every face once (seen from its owner), in storage order.
    ///
    /// ```
    /// use voronet::{Domain, Options, Tessellation};
    /// let d = Domain::cube(1.0, true)?;
    /// let seeds = voronet::seeds::try_poisson(300, &d, 5)?;
    /// let t = Tessellation::new(&d, &seeds, &Options::default())?;
    /// // Each interior face bounds two cells: the face areas sum to half the cells' surfaces.
    /// let faces: f64 = t.iter_faces().map(|f| f.area()).sum();
    /// let cells: f64 = t.iter_cells().map(|c| c.record().area).sum();
    /// assert!((2.0 * faces / cells - 1.0).abs() < 1e-12);
    /// # Ok::<(), voronet::Error>(())
    /// ```
    pub fn iter_faces(&self) -> impl ExactSizeIterator<Item = FaceView<'_>> + '_ {
        (0..self.faces.len() as u32).map(move |k| FaceView {
            t: self,
            id: FaceId(k),
            reversed: false,
        })
    }
}

impl<'t> CellView<'t> {
    /// The cell's handle.
    pub fn id(&self) -> CellId {
        self.id
    }

    /// Volume, centroid, area and counts.
    pub fn record(&self) -> &'t CellRecord {
        &self.t.cells[self.id.0 as usize]
    }

    /// The cell's faces, each oriented for this cell (walls included).
    pub fn faces(&self) -> impl ExactSizeIterator<Item = FaceView<'t>> + 't {
        let t = self.t;
        t.cell_faces(self.id.0 as usize)
            .iter()
            .map(move |r: &FaceRef| FaceView {
                t,
                id: FaceId(r.face),
                reversed: r.reversed,
            })
    }

    /// The neighbouring cells across the faces (walls left out; a periodic neighbour met
    /// through several faces, at different images, is listed once per face).
    pub fn neighbours(&self) -> impl Iterator<Item = CellId> + 't {
        self.faces().filter_map(|f| f.other_cell())
    }
}

impl<'t> FaceView<'t> {
    /// The face's handle.
    pub fn id(&self) -> FaceId {
        self.id
    }

    fn face(&self) -> &'t Face {
        &self.t.faces[self.id.0 as usize]
    }

    /// The owner (the cell whose frame holds the polygon).
    pub fn owner(&self) -> CellId {
        CellId(self.face().owner)
    }

    /// Seen from the neighbour rather than the owner.
    pub fn reversed(&self) -> bool {
        self.reversed
    }

    /// What lies beyond the face for the cell it is seen from: a cell, or a wall.
    pub fn beyond(&self) -> Neighbor {
        let f = self.face();
        if self.reversed {
            Neighbor::Cell(f.owner)
        } else {
            f.neighbor()
        }
    }

    /// The cell beyond the face, unless it is a wall.
    pub fn other_cell(&self) -> Option<CellId> {
        match self.beyond() {
            Neighbor::Cell(j) => Some(CellId(j)),
            Neighbor::Wall { .. } => None,
        }
    }

    /// The face's area.
    pub fn area(&self) -> f64 {
        self.face().area
    }

    /// The unit normal pointing out of the cell it is seen from.
    pub fn normal(&self) -> [f64; 3] {
        let n = self.t.face_normal(self.id.0 as usize);
        if self.reversed { n.map(|x| -x) } else { n }
    }

    /// The polygon in the owner's frame, counter-clockwise seen from outside the owner (for a
    /// reversed view, iterate it backwards for the neighbour's orientation).
    pub fn vertices(&self) -> Polygon<'t> {
        self.t.face_vertices(self.id.0 as usize)
    }

    /// The stored face record.
    pub fn record(&self) -> &'t Face {
        self.face()
    }
}
