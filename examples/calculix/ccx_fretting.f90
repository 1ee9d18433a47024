! A CalculiX model driven through the fretting C ABI from Fortran 2008, as a legacy
! FE code's user does it (the C twin is ccx_fretting.c; this one passes 1-based indices).
!
!   ccx_fretting_f90 JOB P O D
!
! JOB is a CalculiX job: JOB.inp (with the node set NCONTACT and the element set ECONTACT,
! whose face S2 is the contact surface), JOB.sti and JOB.dof written by its
! *FREQUENCY, SOLVER=MATRIXSTORAGE step. The program builds K in CSR (upper triangle,
! 1-based), the contact nodes' DOFs, weights and frames (fretting_surface_facets,
! symmetry planes x = 0 and y = 0), the gaps of the paper's punch 1 and the DOF positions
! (for the nested-dissection order of K), runs indentation
! to 7e-5 m in 5 increments and two tangential cycles of 2e-6 m (8 increments each),
! mu = 0.3, k = 1e-8 1/Pa, and steps the library's own FE body on the punch mesh
! {1, P, O, D} alongside: the forces must agree to 1e-9 relative. Exit status 0 if so.
program ccx_fretting_f90
  use, intrinsic :: iso_c_binding
  use fretting
  implicit none
  real(c_double), parameter :: mu = 0.3d0, wear_k = 1d-8, punch_c = 5d-3, depth = 7d-5, slide = 2d-6
  integer, parameter :: ramp = 5, per_cycle = 8, cycles = 2
  real(c_double), parameter :: pi = 3.14159265358979323846d0
  character(len=512) :: job, arg
  real(c_double), allocatable :: xyz(:, :), p(:, :), pb(:, :)
  real(c_double), allocatable, target :: values(:), cxyz(:, :), weights(:), frames(:, :), gaps(:), positions(:, :)
  integer, allocatable :: elem(:, :), ncontact(:), econtact(:), eq_node(:), eq_dir(:), index_of(:)
  integer(c_int64_t), allocatable, target :: row_ptr(:), col_idx(:), node_dofs(:, :), facets(:, :)
  integer(c_int32_t), allocatable, target :: edge(:)
  integer :: n_nodes, n_elems, n_eq, n_c, n_top, i, c, f, a, b, g, q, r
  integer(c_int64_t) :: nnz
  type(c_ptr) :: h, hb
  type(fretting_punch_mesh), target :: mesh
  type(fretting_options), target :: opts
  type(fretting_info) :: info
  real(c_double), target :: planes(4, 2)
  real(c_double) :: d_n, d_t, big, diff, worst
  logical :: shared

  call get_command_argument(1, job)
  if (command_argument_count() /= 4) stop 'usage: ccx_fretting_f90 JOB PATCH OUTER DEPTH'
  mesh%size = 1d0
  call get_command_argument(2, arg); read (arg, *) mesh%patch
  call get_command_argument(3, arg); read (arg, *) mesh%outer
  call get_command_argument(4, arg); read (arg, *) mesh%depth
  call read_deck(trim(job)//'.inp')
  call read_stiffness(trim(job))
  n_c = size(ncontact)
  n_top = size(econtact)
  print '(a, i0, a, i0, a, i0, a, i0, a)', 'CalculiX model: ', n_nodes, ' nodes, ', n_elems, ' C3D8, ', n_eq, &
       ' equations, ', n_c, ' contact nodes'

  ! The contact surface: coordinates, DOFs (0 = constrained, below index_base 1), facets.
  allocate (index_of(0:ubound(xyz, 2)), cxyz(3, n_c), weights(n_c), frames(9, n_c), gaps(n_c), node_dofs(3, n_c), &
       facets(4, n_top), edge(n_c), p(3, n_c), pb(3, n_c))
  index_of = 0
  node_dofs = 0
  do c = 1, n_c
     index_of(ncontact(c)) = c
     cxyz(:, c) = xyz(:, ncontact(c))
     gaps(c) = punch_c * (cxyz(1, c)**2 + cxyz(2, c)**2)
  end do
  do i = 1, n_eq
     if (eq_node(i) <= ubound(index_of, 1)) then
        if (index_of(eq_node(i)) > 0) node_dofs(eq_dir(i), index_of(eq_node(i))) = i
     end if
  end do
  do f = 1, n_top
     do a = 1, 4
        facets(a, f) = index_of(elem(4 + a, econtact(f)))
        if (facets(a, f) == 0) stop 'a face S2 node of ECONTACT is not in NCONTACT'
     end do
  end do
  planes = reshape([1d0, 0d0, 0d0, 0d0, 0d0, 1d0, 0d0, 0d0], [4, 2])
  call ok(fretting_surface_facets(int(n_c, c_int64_t), c_loc(cxyz), int(n_top, c_int64_t), c_loc(facets), 1_c_int32_t, &
       2_c_int64_t, c_loc(planes), c_null_ptr, c_loc(weights), c_loc(frames)), 'fretting_surface_facets')
  ! The patch's edge: facet sides of one facet only that do not lie in a symmetry plane.
  edge = 0
  do f = 1, n_top
     do a = 1, 4
        b = mod(a, 4) + 1
        shared = .false.
        do g = 1, n_top
           if (g == f) cycle
           do q = 1, 4
              r = mod(q, 4) + 1
              if (facets(q, g) == facets(b, f) .and. facets(r, g) == facets(a, f)) shared = .true.
           end do
        end do
        if (.not. shared .and. .not. (all(cxyz(1, facets([a, b], f)) == 0d0) .or. all(cxyz(2, facets([a, b], f)) == 0d0))) then
           edge(facets(a, f)) = 1
           edge(facets(b, f)) = 1
        end if
     end do
  end do

  ! The position of each equation's node: fretting_create orders K by nested dissection.
  allocate (positions(3, n_eq))
  do i = 1, n_eq
     positions(:, i) = xyz(:, eq_node(i))
  end do
  call ok(fretting_options_default(opts), 'fretting_options_default')
  opts%dof_positions = c_loc(positions)
  call ok(fretting_create(int(n_eq, c_int64_t), c_loc(row_ptr), c_loc(col_idx), c_loc(values), 1_c_int32_t, 1_c_int32_t, &
       int(n_c, c_int64_t), c_loc(node_dofs), c_loc(frames), c_loc(gaps), c_loc(weights), mu, wear_k, c_loc(opts), h), &
       'fretting_create')
  call ok(fretting_set_patch_edge(h, c_loc(edge), int(n_c, c_int64_t)), 'fretting_set_patch_edge')
  call ok(fretting_create_punch(1_c_int32_t, c_loc(mesh), mu, wear_k, c_null_ptr, hb), 'fretting_create_punch')

  worst = 0
  do i = 1, ramp + per_cycle * cycles
     if (i <= ramp) then
        d_n = depth * i / ramp
        d_t = 0
     else
        d_n = depth
        d_t = slide * sin(2 * pi * mod(i - ramp, per_cycle) / per_cycle)
     end if
     call ok(fretting_set_foundation(h, d_n, d_t, 0d0), 'fretting_set_foundation')
     call ok(fretting_step(h, 1d0, c_null_ptr, 0_c_int64_t), 'fretting_step')
     call ok(fretting_set_foundation(hb, d_n, d_t, 0d0), 'fretting_set_foundation')
     call ok(fretting_step(hb, 1d0, c_null_ptr, 0_c_int64_t), 'fretting_step (built-in)')
     call ok(get_p(h, p), 'fretting_get_state')
     call ok(get_p(hb, pb), 'fretting_get_state')
     big = maxval(abs(pb))
     diff = maxval(abs(p - pb))
     if (big > 0) worst = max(worst, diff / big)
  end do
  call ok(fretting_get_info(h, info), 'fretting_get_info')
  print '(a, i0, a, 3es14.6, a)', 'increment ', ramp + per_cycle * cycles, ': force (', info%force, ') N'
  print '(a, es9.2, a)', 'forces against the built-in FE body on the same grid: largest difference ', worst, &
       ' of the largest force (tolerance 1e-9)'
  call fretting_free(h)
  call fretting_free(hb)
  if (.not. (worst <= 1d-9)) then
     print '(a)', 'ccx_fretting_f90: FAILED'
     stop 1
  end if
  print '(a)', 'ccx_fretting_f90: every check holds'

contains

  subroutine ok(s, what)
    integer(c_int32_t), intent(in) :: s
    character(*), intent(in) :: what
    character(kind=c_char), target :: msg(1024)
    integer(c_size_t) :: n
    if (s == FRETTING_STATUS_OK) return
    n = fretting_last_error_message(c_loc(msg), 1024_c_size_t)
    print '(a, a, i0, a, 1024a)', what, ' failed (status ', s, '): ', msg(1:min(n, 1023_c_size_t))
    stop 1
  end subroutine

  integer(c_int32_t) function get_p(hh, pp)
    type(c_ptr), intent(in) :: hh
    real(c_double), target, intent(inout) :: pp(:, :)
    get_p = fretting_get_state(hh, int(size(pp, 2), c_int64_t), c_loc(pp), c_null_ptr, c_null_ptr, c_null_ptr, c_null_ptr)
  end function

  function upper(s) result(u)
    character(*), intent(in) :: s
    character(len=len(s)) :: u
    integer :: k
    u = s
    do k = 1, len(s)
       if (u(k:k) >= 'a' .and. u(k:k) <= 'z') u(k:k) = achar(iachar(u(k:k)) - 32)
    end do
  end function

  ! Appends the comma-separated integers of a data line to list(1:n).
  subroutine append_ids(line, list, n)
    character(*), intent(in) :: line
    integer, allocatable, intent(inout) :: list(:)
    integer, intent(inout) :: n
    integer :: s, e, v
    integer, allocatable :: t(:)
    s = 1
    do while (s <= len_trim(line))
       e = index(line(s:), ',')
       if (e == 0) then
          e = len_trim(line) + 1
       else
          e = s + e - 1
       end if
       if (len_trim(line(s:e - 1)) > 0) then
          read (line(s:e - 1), *) v
          if (n == size(list)) then
             allocate (t(2 * size(list)))
             t(1:n) = list(1:n)
             call move_alloc(t, list)
          end if
          n = n + 1
          list(n) = v
       end if
       s = e + 1
    end do
  end subroutine

  subroutine read_deck(path)
    character(*), intent(in) :: path
    character(len=1024) :: line, key
    integer :: u, ios, mode, id, v(9), nn, ne, nt
    real(c_double) :: x(3)
    real(c_double), allocatable :: tx(:, :)
    integer, allocatable :: te(:, :)
    allocate (xyz(3, 0:1023), elem(8, 0:1023), ncontact(256), econtact(256))
    xyz = 0
    elem = 0
    n_nodes = 0
    n_elems = 0
    nn = 0
    nt = 0
    mode = 0
    open (newunit=u, file=path, status='old', action='read', iostat=ios)
    if (ios /= 0) stop 'cannot open the deck'
    do
       read (u, '(a)', iostat=ios) line
       if (ios /= 0) exit
       if (line(1:1) == '*') then
          if (line(2:2) == '*') cycle
          key = upper(line)
          mode = 0
          if (key(1:5) == '*NODE' .and. (key(6:6) == ',' .or. len_trim(key) == 5)) mode = 1
          if (key(1:8) == '*ELEMENT') mode = 2
          if (key(1:5) == '*NSET' .and. index(key, 'NSET=NCONTACT') > 0) mode = 3
          if (key(1:6) == '*ELSET' .and. index(key, 'ELSET=ECONTACT') > 0) mode = 4
          cycle
       end if
       select case (mode)
       case (1)
          read (line, *) id, x
          do while (id > ubound(xyz, 2))
             allocate (tx(3, 0:2 * ubound(xyz, 2) + 1))
             tx = 0
             tx(:, 0:ubound(xyz, 2)) = xyz
             call move_alloc(tx, xyz)
          end do
          xyz(:, id) = x
          n_nodes = max(n_nodes, id)
       case (2)
          read (line, *) v
          ne = v(1)
          do while (ne > ubound(elem, 2))
             allocate (te(8, 0:2 * ubound(elem, 2) + 1))
             te = 0
             te(:, 0:ubound(elem, 2)) = elem
             call move_alloc(te, elem)
          end do
          elem(:, ne) = v(2:9)
          n_elems = n_elems + 1
       case (3)
          call append_ids(line, ncontact, nn)
       case (4)
          call append_ids(line, econtact, nt)
       end select
    end do
    close (u)
    if (nn == 0 .or. nt == 0) stop 'the deck needs the node set NCONTACT and the element set ECONTACT'
    ncontact = ncontact(1:nn)
    econtact = econtact(1:nt)
  end subroutine

  subroutine read_stiffness(name)
    character(*), intent(in) :: name
    character(len=64) :: line
    integer :: u, ios, dot, k, ii, jj
    integer, allocatable :: ri(:), ci(:), tmp(:)
    integer(c_int64_t), allocatable :: next(:)
    real(c_double), allocatable :: v(:), tv(:)
    real(c_double) :: x
    allocate (eq_node(4096), eq_dir(4096))
    n_eq = 0
    open (newunit=u, file=name//'.dof', status='old', action='read', iostat=ios)
    if (ios /= 0) stop 'cannot open JOB.dof'
    do
       read (u, '(a)', iostat=ios) line
       if (ios /= 0) exit
       dot = index(line, '.')
       if (dot == 0) stop 'a .dof line is not node.direction'
       if (n_eq == size(eq_node)) then
          allocate (tmp(2 * n_eq)); tmp(1:n_eq) = eq_node; call move_alloc(tmp, eq_node)
          allocate (tmp(2 * n_eq)); tmp(1:n_eq) = eq_dir; call move_alloc(tmp, eq_dir)
       end if
       n_eq = n_eq + 1
       read (line(1:dot - 1), *) eq_node(n_eq)
       read (line(dot + 1:), *) eq_dir(n_eq)
    end do
    close (u)
    allocate (ri(65536), ci(65536), v(65536))
    nnz = 0
    open (newunit=u, file=name//'.sti', status='old', action='read', iostat=ios)
    if (ios /= 0) stop 'cannot open JOB.sti'
    do
       read (u, *, iostat=ios) ii, jj, x
       if (ios /= 0) exit
       if (ii < 1 .or. jj < ii .or. jj > n_eq) stop '.sti entry outside the upper triangle of K'
       if (nnz == size(ri)) then
          allocate (tmp(2 * nnz)); tmp(1:nnz) = ri; call move_alloc(tmp, ri)
          allocate (tmp(2 * nnz)); tmp(1:nnz) = ci; call move_alloc(tmp, ci)
          allocate (tv(2 * nnz)); tv(1:nnz) = v; call move_alloc(tv, v)
       end if
       nnz = nnz + 1
       ri(nnz) = ii
       ci(nnz) = jj
       v(nnz) = x
    end do
    close (u)
    ! Upper triangle by columns = rows of its transpose: count, then place (1-based CSR).
    allocate (row_ptr(n_eq + 1), col_idx(nnz), values(nnz), next(n_eq))
    row_ptr = 0
    do k = 1, int(nnz)
       row_ptr(ri(k) + 1) = row_ptr(ri(k) + 1) + 1
    end do
    row_ptr(1) = 1
    do k = 1, n_eq
       row_ptr(k + 1) = row_ptr(k + 1) + row_ptr(k)
    end do
    next = row_ptr(1:n_eq)
    do k = 1, int(nnz)
       col_idx(next(ri(k))) = ci(k)
       values(next(ri(k))) = v(k)
       next(ri(k)) = next(ri(k)) + 1
    end do
  end subroutine
end program ccx_fretting_f90
