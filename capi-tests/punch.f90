! The paper's first punch from a Fortran program: the exported K and contact data
! renumbered from 1 (as a Fortran FE code holds them), passed with index_base = 1,
! stepped through 40 increments and compared with the built-in punch to 1e-12.
program punch_fortran
  use, intrinsic :: iso_c_binding
  use fretting
  implicit none
  integer(c_int64_t) :: n_dofs, nnz, nc
  integer(c_int64_t), allocatable, target :: row_ptr(:), col_idx(:), node_dofs(:,:)
  real(c_double), allocatable, target :: values(:), frames(:,:), gaps(:), weights(:), p1(:,:), p2(:,:)
  type(fretting_options), target :: opts
  type(fretting_info) :: info
  type(c_ptr) :: raw, ref
  integer :: k
  real(c_double) :: d, worst, worn

  call check(fretting_export_punch(1, c_null_ptr, n_dofs, nnz, nc, c_null_ptr, c_null_ptr, c_null_ptr, c_null_ptr, &
       c_null_ptr, c_null_ptr, c_null_ptr), "export sizes")
  allocate(row_ptr(n_dofs + 1), col_idx(nnz), values(nnz), node_dofs(3, nc), frames(9, nc), gaps(nc), weights(nc))
  allocate(p1(3, nc), p2(3, nc))
  call check(fretting_export_punch(1, c_null_ptr, n_dofs, nnz, nc, c_loc(row_ptr), c_loc(col_idx), c_loc(values), &
       c_loc(node_dofs), c_loc(frames), c_loc(gaps), c_loc(weights)), "export")
  ! Fortran numbering: DOFs from 1, a constrained component is 0 (below the base).
  row_ptr = row_ptr + 1
  col_idx = col_idx + 1
  node_dofs = node_dofs + 1
  call check(fretting_options_default(opts), "options")
  opts%tolerance = 1d-13
  call check(fretting_create(n_dofs, c_loc(row_ptr), c_loc(col_idx), c_loc(values), 0, 1, nc, c_loc(node_dofs), &
       c_loc(frames), c_loc(gaps), c_loc(weights), 0.3d0, 1d-11, c_loc(opts), raw), "create")
  call check(fretting_create_punch(1, c_null_ptr, 0.3d0, 1d-11, c_loc(opts), ref), "create built-in")
  worst = 0
  worn = 0
  do k = 1, 40
     d = 7d-5 * k / 40
     call check(fretting_set_foundation(raw, d, 0d0, 0d0), "foundation")
     call check(fretting_set_foundation(ref, d, 0d0, 0d0), "foundation")
     call check(fretting_step(raw, 1d0, c_null_ptr, 0_c_int64_t), "step")
     call check(fretting_step(ref, 1d0, c_null_ptr, 0_c_int64_t), "step")
     call check(fretting_get_state(raw, nc, c_loc(p1), c_null_ptr, c_null_ptr, c_null_ptr, c_null_ptr), "state")
     call check(fretting_get_state(ref, nc, c_loc(p2), c_null_ptr, c_null_ptr, c_null_ptr, c_null_ptr), "state")
     worst = max(worst, maxval(abs(p1 - p2)) / maxval(abs(p2)))
     call check(fretting_get_info(raw, info), "info")
     worn = worn + info%worn_volume_step
  end do
  print '(a, es12.5, a, es9.2)', 'punch.f90: force ', info%force(1), ' N, worst |dP|/|P| ', worst
  ! A bad call from Fortran: the error names the argument.
  if (fretting_step(raw, -1d0, c_null_ptr, 0_c_int64_t) /= FRETTING_STATUS_INVALID_ARGUMENT) error stop "dt < 0 accepted"
  if (fretting_error_key() /= "dt") error stop "the error does not name dt"
  if (len(fretting_error_string()) == 0) error stop "no error message"
  call fretting_free(raw)
  call fretting_free(ref)
  if (worst > 1d-12) error stop "raw and built-in solvers differ"
  ! The last members of fretting_info line up with the C struct's.
  if (abs(worn - info%worn_volume) > 1d-12 * info%worn_volume) error stop "the increments' worn volumes do not add up"
  if (info%entry_worn_volume_step < 0 .or. info%entry_worn_volume_step > info%worn_volume_step) error stop "entry wear"

contains
  subroutine check(status, what)
    integer(c_int32_t), intent(in) :: status
    character(*), intent(in) :: what
    if (status /= FRETTING_STATUS_OK) then
       print *, what, ' failed: ', fretting_error_string()
       error stop 1
    end if
  end subroutine check
end program punch_fortran
