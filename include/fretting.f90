! Fortran 2008 interfaces (ISO_C_BINDING) to every function of fretting.h.
! Arrays are passed as type(c_ptr) (use c_loc(x) on a target array, or c_null_ptr
! where the C function accepts NULL). Layout: node-major, components fastest, so
! real(c_double) p(3, n) matches C double p[n][3]. Units SI.
module fretting
  use, intrinsic :: iso_c_binding
  implicit none

  ! FRETTING_ABI_VERSION of the C header (Fortran names are case-insensitive, so it
  ! cannot share its name with the function fretting_abi_version).
  integer(c_int32_t), parameter :: FRETTING_HEADER_ABI_VERSION = 12
  integer(c_int32_t), parameter :: FRETTING_STATUS_OK = 0, FRETTING_STATUS_NULL_POINTER = 1, &
       FRETTING_STATUS_INVALID_ARGUMENT = 2, FRETTING_STATUS_NON_FINITE = 3, FRETTING_STATUS_SINGULAR = 4, &
       FRETTING_STATUS_NOT_CONVERGED = 5, FRETTING_STATUS_BUFFER_TOO_SMALL = 6, FRETTING_STATUS_INTERNAL = 7
  integer(c_int32_t), parameter :: FRETTING_CONTACT_OPEN = 0, FRETTING_CONTACT_STICK = 1, FRETTING_CONTACT_SLIP = 2

  type, bind(c) :: fretting_options
     integer(c_int32_t) :: penalty_kind
     real(c_double) :: penalty_value
     real(c_double) :: tolerance
     real(c_double) :: paper_theta
     integer(c_int32_t) :: max_iterations
     integer(c_int32_t) :: max_line_search
     integer(c_int32_t) :: max_cuts
     integer(c_int32_t) :: patch_edge
     !> Relative accuracy of each call's step (default 1e-2; 0: one backward-Euler
     !> increment per call, the paper's); contact_entry and wear_rule 0 (defaults:
     !> interpolated, trapezoidal) or 1 (the paper's).
     real(c_double) :: accuracy
     integer(c_int32_t) :: contact_entry
     integer(c_int32_t) :: wear_rule
     !> fretting_create only: c_null_ptr (AMD) or c_loc of dof_positions(3, n_dofs) (m),
     !> the position of each DOF's node, for a nested dissection by coordinates.
     type(c_ptr) :: dof_positions
     !> fretting_create only: c_null_ptr, or a solver made by fretting_create for a K of
     !> the same sparsity pattern and node_dofs whose analysis to reuse.
     type(c_ptr) :: analysis_of
  end type fretting_options

  !> Mesh of the built-in punch (pass c_loc of one, or c_null_ptr for the paper's).
  type, bind(c) :: fretting_punch_mesh
     real(c_double) :: size
     integer(c_int32_t) :: patch, outer, depth
  end type fretting_punch_mesh

  type, bind(c) :: fretting_info
     integer(c_int64_t) :: n_dofs, n_contact
     real(c_double) :: time
     integer(c_int64_t) :: increments, iterations, line_search_reductions
     real(c_double) :: residual
     integer(c_int64_t) :: n_open, n_stick, n_slip
     real(c_double) :: force(3), force_global(3)
     real(c_double) :: max_pressure, contact_area, stick_area, worn_volume, max_wear
     real(c_double) :: dissipation_step, dissipation_total
     integer(c_int64_t) :: n_patterns, n_rigid
     integer(c_int64_t) :: n_edge_contact
     integer(c_int64_t) :: factor_nonzeros
     real(c_double) :: foundation(3)
     real(c_double) :: worn_volume_step, entry_worn_volume_step, wear_rule_excess_step
     integer(c_int64_t) :: substeps
     real(c_double) :: worn_volume_error_step
  end type fretting_info

  interface
     function fretting_version() bind(c, name="fretting_version")
       import :: c_ptr
       type(c_ptr) :: fretting_version
     end function
     function fretting_abi_version() bind(c, name="fretting_abi_version")
       import :: c_int32_t
       integer(c_int32_t) :: fretting_abi_version
     end function
     function fretting_last_error_message(buf, len) bind(c, name="fretting_last_error_message")
       import :: c_ptr, c_size_t
       type(c_ptr), value :: buf
       integer(c_size_t), value :: len
       integer(c_size_t) :: fretting_last_error_message
     end function
     function fretting_last_error_key(buf, len) bind(c, name="fretting_last_error_key")
       import :: c_ptr, c_size_t
       type(c_ptr), value :: buf
       integer(c_size_t), value :: len
       integer(c_size_t) :: fretting_last_error_key
     end function
     function fretting_options_default(opts) bind(c, name="fretting_options_default")
       import :: c_int32_t, fretting_options
       type(fretting_options), intent(out) :: opts
       integer(c_int32_t) :: fretting_options_default
     end function
     function fretting_create(n_dofs, row_ptr, col_idx, values, upper, index_base, n_contact, node_dofs, frames, &
          gaps, weights, mu, wear, opts, out) bind(c, name="fretting_create")
       import :: c_int32_t, c_int64_t, c_double, c_ptr
       integer(c_int64_t), value :: n_dofs, n_contact
       type(c_ptr), value :: row_ptr, col_idx, values, node_dofs, frames, gaps, weights, opts
       integer(c_int32_t), value :: upper, index_base
       real(c_double), value :: mu, wear
       type(c_ptr), intent(out) :: out
       integer(c_int32_t) :: fretting_create
     end function
     !> facets(4, n_facets): node indices (index_base 0 or 1), a 4th below index_base
     !> makes a triangle; planes(4, n_planes) = (a, b, c, d) of a x + b y + c z = d;
     !> tangent(3): the surface's one tangent direction, or c_null_ptr for the default.
     function fretting_surface_facets(n_contact, xyz, n_facets, facets, index_base, n_planes, planes, &
          tangent, weights, frames) bind(c, name="fretting_surface_facets")
       import :: c_int32_t, c_int64_t, c_ptr
       integer(c_int64_t), value :: n_contact, n_facets, n_planes
       type(c_ptr), value :: xyz, facets, planes, tangent, weights, frames
       integer(c_int32_t), value :: index_base
       integer(c_int32_t) :: fretting_surface_facets
     end function
     !> matrix(n_rows, n_rows): condensed stiffness (kind 0) or compliance (kind 1), symmetric;
     !> pattern_u(n_rows, n_patterns): the retained DOFs' displacements under each load pattern.
     function fretting_create_condensed(n_rows, matrix, kind, index_base, n_contact, node_dofs, frames, gaps, &
          weights, mu, wear, n_patterns, pattern_u, opts, out) bind(c, name="fretting_create_condensed")
       import :: c_int32_t, c_int64_t, c_double, c_ptr
       integer(c_int64_t), value :: n_rows, n_contact, n_patterns
       type(c_ptr), value :: matrix, node_dofs, frames, gaps, weights, pattern_u, opts
       integer(c_int32_t), value :: kind, index_base
       real(c_double), value :: mu, wear
       type(c_ptr), intent(out) :: out
       integer(c_int32_t) :: fretting_create_condensed
     end function
     function fretting_get_compliance(h, n_contact, w, frames) bind(c, name="fretting_get_compliance")
       import :: c_int32_t, c_int64_t, c_ptr
       type(c_ptr), value :: h, w, frames
       integer(c_int64_t), value :: n_contact
       integer(c_int32_t) :: fretting_get_compliance
     end function
     function fretting_create_punch(profile, mesh, mu, wear, opts, out) bind(c, name="fretting_create_punch")
       import :: c_int32_t, c_double, c_ptr
       integer(c_int32_t), value :: profile
       type(c_ptr), value :: mesh, opts
       real(c_double), value :: mu, wear
       type(c_ptr), intent(out) :: out
       integer(c_int32_t) :: fretting_create_punch
     end function
     !> path: a NUL-terminated file name (e.g. "scene.toml"//c_null_char passed by c_loc).
     function fretting_create_from_scene(path, opts, out) bind(c, name="fretting_create_from_scene")
       import :: c_int32_t, c_ptr
       type(c_ptr), value :: path, opts
       type(c_ptr), intent(out) :: out
       integer(c_int32_t) :: fretting_create_from_scene
     end function
     function fretting_step_loads(h, dt, a, n) bind(c, name="fretting_step_loads")
       import :: c_int32_t, c_int64_t, c_double, c_ptr
       type(c_ptr), value :: h, a
       real(c_double), value :: dt
       integer(c_int64_t), value :: n
       integer(c_int32_t) :: fretting_step_loads
     end function
     subroutine fretting_free(h) bind(c, name="fretting_free")
       import :: c_ptr
       type(c_ptr), value :: h
     end subroutine
     function fretting_set_foundation(h, d_n, d_t, d_o) bind(c, name="fretting_set_foundation")
       import :: c_int32_t, c_double, c_ptr
       type(c_ptr), value :: h
       real(c_double), value :: d_n, d_t, d_o
       integer(c_int32_t) :: fretting_set_foundation
     end function
     !> direction 0 (n), 1 (t), 2 (o); kind 0: position value (m), 1: force value (N).
     function fretting_set_drive(h, direction, kind, value) bind(c, name="fretting_set_drive")
       import :: c_int32_t, c_double, c_ptr
       type(c_ptr), value :: h
       integer(c_int32_t), value :: direction, kind
       real(c_double), value :: value
       integer(c_int32_t) :: fretting_set_drive
     end function
     function fretting_set_patch_edge(h, edge, n_contact) bind(c, name="fretting_set_patch_edge")
       import :: c_int32_t, c_int64_t, c_ptr
       type(c_ptr), value :: h, edge
       integer(c_int64_t), value :: n_contact
       integer(c_int32_t) :: fretting_set_patch_edge
     end function
     function fretting_step(h, dt, f, n) bind(c, name="fretting_step")
       import :: c_int32_t, c_int64_t, c_double, c_ptr
       type(c_ptr), value :: h, f
       real(c_double), value :: dt
       integer(c_int64_t), value :: n
       integer(c_int32_t) :: fretting_step
     end function
     function fretting_get_info(h, info) bind(c, name="fretting_get_info")
       import :: c_int32_t, c_ptr, fretting_info
       type(c_ptr), value :: h
       type(fretting_info), intent(out) :: info
       integer(c_int32_t) :: fretting_get_info
     end function
     function fretting_get_state(h, n_contact, p, pressure, slip, wear, status) bind(c, name="fretting_get_state")
       import :: c_int32_t, c_int64_t, c_ptr
       type(c_ptr), value :: h, p, pressure, slip, wear, status
       integer(c_int64_t), value :: n_contact
       integer(c_int32_t) :: fretting_get_state
     end function
     function fretting_get_displacement(h, f, u, n_dofs) bind(c, name="fretting_get_displacement")
       import :: c_int32_t, c_int64_t, c_ptr
       type(c_ptr), value :: h, f, u
       integer(c_int64_t), value :: n_dofs
       integer(c_int32_t) :: fretting_get_displacement
     end function
     function fretting_set_foundation_frame(h, n, t) bind(c, name="fretting_set_foundation_frame")
       import :: c_int32_t, c_ptr
       type(c_ptr), value :: h, n, t
       integer(c_int32_t) :: fretting_set_foundation_frame
     end function
     function fretting_get_stresses(h, a, n_a, n_points, points, stress) bind(c, name="fretting_get_stresses")
       import :: c_int32_t, c_int64_t, c_ptr
       type(c_ptr), value :: h, a, points, stress
       integer(c_int64_t), value :: n_a
       integer(c_int64_t), intent(inout) :: n_points
       integer(c_int32_t) :: fretting_get_stresses
     end function
     function fretting_checkpoint_size(h, size) bind(c, name="fretting_checkpoint_size")
       import :: c_int32_t, c_size_t, c_ptr
       type(c_ptr), value :: h
       integer(c_size_t), intent(out) :: size
       integer(c_int32_t) :: fretting_checkpoint_size
     end function
     function fretting_checkpoint_save(h, buf, len) bind(c, name="fretting_checkpoint_save")
       import :: c_int32_t, c_size_t, c_ptr
       type(c_ptr), value :: h, buf
       integer(c_size_t), value :: len
       integer(c_int32_t) :: fretting_checkpoint_save
     end function
     function fretting_checkpoint_restore(h, buf, len) bind(c, name="fretting_checkpoint_restore")
       import :: c_int32_t, c_size_t, c_ptr
       type(c_ptr), value :: h, buf
       integer(c_size_t), value :: len
       integer(c_int32_t) :: fretting_checkpoint_restore
     end function
     function fretting_checkpoint_carry(h, buf, len) bind(c, name="fretting_checkpoint_carry")
       import :: c_int32_t, c_size_t, c_ptr
       type(c_ptr), value :: h, buf
       integer(c_size_t), value :: len
       integer(c_int32_t) :: fretting_checkpoint_carry
     end function
     function fretting_export_punch(profile, mesh, n_dofs, nnz, n_contact, row_ptr, col_idx, values, node_dofs, &
          frames, gaps, weights) bind(c, name="fretting_export_punch")
       import :: c_int32_t, c_int64_t, c_ptr
       integer(c_int32_t), value :: profile
       type(c_ptr), value :: mesh
       integer(c_int64_t), intent(out) :: n_dofs, nnz, n_contact
       type(c_ptr), value :: row_ptr, col_idx, values, node_dofs, frames, gaps, weights
       integer(c_int32_t) :: fretting_export_punch
     end function
  end interface

contains

  !> The calling thread's last error message as a Fortran string.
  function fretting_error_string() result(msg)
    character(len=:), allocatable :: msg
    msg = last_error(.false.)
  end function fretting_error_string

  !> What the calling thread's last error names (fretting_last_error_key) as a Fortran
  !> string: the argument, the matrix or the failure's kind. Match on it, not on the message.
  function fretting_error_key() result(key)
    character(len=:), allocatable :: key
    key = last_error(.true.)
  end function fretting_error_key

  function last_error(of_key) result(text)
    logical, intent(in) :: of_key
    character(len=:), allocatable :: text
    character(kind=c_char), allocatable, target :: buf(:)
    integer(c_size_t) :: n
    integer :: i
    if (of_key) then
       n = fretting_last_error_key(c_null_ptr, 0_c_size_t)
       allocate(buf(n + 1))
       n = fretting_last_error_key(c_loc(buf), n + 1)
    else
       n = fretting_last_error_message(c_null_ptr, 0_c_size_t)
       allocate(buf(n + 1))
       n = fretting_last_error_message(c_loc(buf), n + 1)
    end if
    allocate(character(len=n) :: text)
    do i = 1, int(n)
       text(i:i) = buf(i)
    end do
  end function last_error
end module fretting
